"""One command at a time per output: a lock beside the output, held while the command writes it.

The lock is ``flock`` on ``.<name>.lock`` in the output's parent directory (beside it, since a
run's record directory is replaced whole when the run ends). The kernel releases it when its
holder dies however it dies, so a lock is never stale; its file names the holder's pid and
command. A second command for the same output is refused at once (``ConfigError``), before
any work.
"""

from __future__ import annotations

import fcntl
import logging
import os
import sys
from pathlib import Path
from types import TracebackType

from joinery.errors import ConfigError

log = logging.getLogger(__name__)


def lock_path(out: Path) -> Path:
    """The lock file of output ``out`` (an absolute path, symbolic links resolved)."""
    return out.parent / f".{out.name}.lock"


class OutputLock:
    """Held while one command writes ``out``; ``source`` is named in the refusal."""

    def __init__(self, out: Path, source: str = "command line"):
        self.out, self.source = out, source
        self.path = lock_path(out)
        self._fd: int | None = None

    def acquire(self) -> OutputLock:
        """Take the lock, or raise ``ConfigError`` naming the command that holds it."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 512, 0).decode(errors="replace").strip() or "another process"
                os.close(fd)
                raise ConfigError(self.source, [f"output {self.out} is in use: {holder} is writing it "
                                                "(wait for it to end, or choose another output)"]) from None
            try:  # the holder before us may have removed the file after we opened it: take the new one
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} ({' '.join(['joinery', *sys.argv[1:3]])})\n".encode(), 0)
        self._fd = fd
        log.debug("locked %s", self.path)
        return self

    def release(self) -> None:
        """Remove the lock file and let go (a waiter that opened it first sees it gone and retries)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.release()
