"""Where commands write: the one rule for directories of records and of model files.

A record directory (a run's, a scan's, a grasp's) is refused when writing it would
destroy something that is no earlier record of the same kind: a file, or a non-empty
directory without the kind's marker file. A record is written into a fresh sibling
directory (``.<name>.<state>-<pid>``) and moved into place when it is complete,
replacing the earlier record (a run's whole directory; a scan's or a grasp's files, beside
which a user's own files may stay); a command that fails or dies leaves it as it was.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Sequence
from pathlib import Path


def directory_problems(label: str, path: Path) -> list[str]:
    """Why ``path`` is no writable directory and cannot be made one (``label`` names it)."""
    if path.exists():
        if not path.is_dir():
            return [f"{label}: is a file, not a directory"]
        if not os.access(path, os.W_OK | os.X_OK):
            return [f"{label}: is not writable"]
        return []
    parent = next(p for p in path.absolute().parents if p.exists())
    if not parent.is_dir():
        return [f"{label}: cannot be made: {parent} is a file"]
    if not os.access(parent, os.W_OK | os.X_OK):
        return [f"{label}: cannot be made: {parent} is not writable"]
    return []


def record_problems(label: str, out: Path, marker: str, what: str) -> list[str]:
    """Why ``out`` cannot take a record of ``what`` (marked by its file ``marker``)."""
    if out.is_dir():
        try:
            holds = [entry.name for entry in out.iterdir()]
        except OSError as error:
            return [f"{label}: cannot be read: {error.strerror or error}"]
        if holds and marker not in holds:
            return [f"{label}: a directory that is not empty and holds no {what} ({marker}): "
                    f"refusing to write into it"]
    return directory_problems(label, out)


def replace_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a sibling ``.partial`` file and a rename: never half a
    file under the real name."""
    partial = path.with_name(f".{path.name}.partial")
    partial.write_text(text, encoding="utf-8")
    partial.replace(path)
    return path


def fresh_directory(out: Path, state: str) -> Path:
    """An empty sibling of ``out`` for a record being written (its parents made)."""
    fresh = out.parent / f".{out.name}.{state}-{os.getpid()}"
    if fresh.exists():
        shutil.rmtree(fresh)
    fresh.mkdir(parents=True)
    return fresh


def move_into_place(fresh: Path, out: Path, files: Sequence[str] | None = None) -> None:
    """Replace the record at ``out`` by the complete one in ``fresh``: the whole directory, or
    only the record's ``files`` when given (one the new record lacks goes; other files stay)."""
    if files is None:
        if out.exists():
            shutil.rmtree(out)
        fresh.rename(out)
        return
    out.mkdir(parents=True, exist_ok=True)
    for name in files:
        if (fresh / name).exists():
            (fresh / name).replace(out / name)
        elif (out / name).exists():
            (out / name).unlink()
