"""Where commands write: the one rule for directories of records and of model files.

A record directory (a run's, a scan's, a grasp's) is refused when writing it would
destroy something that is no earlier record of the same kind: a file, or a non-empty
directory without the kind's marker file. A record is written into a fresh sibling
directory (``.<name>.<state>-<pid>``) and moved into place when it is complete,
replacing the earlier record (a run's whole directory; a scan's or a grasp's files, beside
which a user's own files may stay); a command that fails or dies leaves it as it was.
Outputs are named by their real place (``resolved``): ``.``, a relative path or a symbolic
link to a record work as the directory they stand for.
"""

from __future__ import annotations

import glob
import os
import shutil
from collections.abc import Sequence
from pathlib import Path


def resolved(out: Path) -> Path:
    """``out`` as an absolute path with symbolic links resolved: a record named ``.`` or through a
    link is written where it really is (the link stays a link)."""
    return Path(os.path.realpath(out))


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
    file under the real name (a write that fails, a full disk say, leaves no partial file)."""
    partial = path.with_name(f".{path.name}.partial")
    try:
        partial.write_text(text, encoding="utf-8")
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    partial.replace(path)
    return path


def fresh_directory(out: Path, state: str) -> Path:
    """An empty sibling of ``out`` (a ``resolved`` path) for a record being written (its parents made)."""
    fresh = out.parent / f".{out.name}.{state}-{os.getpid()}"
    if fresh.exists():
        shutil.rmtree(fresh)
    fresh.mkdir(parents=True)
    return fresh


def stale_directories(out: Path, state: str) -> list[Path]:
    """Fresh siblings of ``out`` in ``state`` left by other processes (call it holding ``out``'s
    lock: then none of them is being written)."""
    mine = f".{out.name}.{state}-{os.getpid()}"
    return sorted(p for p in out.parent.glob(f".{glob.escape(out.name)}.{state}-*")
                  if p.name != mine and p.name.rpartition("-")[2].isdigit() and p.is_dir())


def move_into_place(fresh: Path, out: Path, files: Sequence[str] | None = None) -> None:
    """Replace the record at ``out`` (a ``resolved`` path) by the complete one in ``fresh``: the
    whole directory, or only the record's ``files`` when given (one the new record lacks goes;
    other files stay).

    The whole directory is swapped by two renames, the earlier record set aside first and
    removed last, so that a failure between them loses neither. A directory that holds the
    working directory (``--out .``) keeps its place: its entries are replaced instead."""
    if files is None:
        if out.exists() and _holds_working_directory(out):
            files = sorted({p.name for p in fresh.iterdir()} | {p.name for p in out.iterdir()})
        else:
            earlier = out.parent / f".{out.name}.replaced-{os.getpid()}"
            if out.exists():
                out.rename(earlier)
            fresh.rename(out)
            if earlier.exists():
                shutil.rmtree(earlier)
            return
    out.mkdir(parents=True, exist_ok=True)
    for name in files:
        if (fresh / name).exists():
            (fresh / name).replace(out / name)
        elif (out / name).is_dir() and not (out / name).is_symlink():
            shutil.rmtree(out / name)
        elif (out / name).exists() or (out / name).is_symlink():
            (out / name).unlink()
    if fresh.is_dir() and not any(fresh.iterdir()):
        fresh.rmdir()


def _holds_working_directory(out: Path) -> bool:
    try:
        here = Path.cwd().resolve()
    except FileNotFoundError:
        return False
    return here == out or out in here.parents
