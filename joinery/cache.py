"""The on-disk cache of grasping: decomposed object bodies and hand-only URDFs.

Files live under ``$JOINERY_CACHE/bodies``, else ``~/.cache/joinery/bodies``, named by a
hash of what they were made from, and are written atomically (a temporary file of this
process, then a rename), so concurrent runs never read half a file.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_path() -> Path:
    """``$JOINERY_CACHE/bodies``, else ``~/.cache/joinery/bodies`` (not created)."""
    root = os.environ.get("JOINERY_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "joinery") / "bodies"


def cache_dir() -> Path:
    """:func:`cache_path`, created."""
    path = cache_path()
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file of this process and a rename."""
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
