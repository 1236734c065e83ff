"""Standard output and error that outlive their reader.

``joinery run TASK | head -3``: once ``head`` has its lines it exits, and every later write
to the pipe fails (``BrokenPipeError``). The command's work must not stop or lie about its
end because nobody reads its chatter any more: a ``ReaderGone`` stream sends what is written
after its reader went to ``/dev/null``, and the command goes on to its real exit status.
"""

from __future__ import annotations

import os
from typing import Any, TextIO


class ReaderGone:
    """Wraps a text stream; writes after its reader went away are dropped (``gone`` says so)."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self.gone = False

    def write(self, text: str) -> int:
        if not self.gone:
            try:
                return self._stream.write(text)
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self.gone:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._drop()

    def _drop(self) -> None:
        """From now on the stream's descriptor writes to /dev/null (so the interpreter's last flush
        at exit finds nobody gone either)."""
        self.gone = True
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):  # no descriptor (a test's capture): nothing to redirect
            pass

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)
