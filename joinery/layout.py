"""One import root: the top-level folders are subpackages of ``joinery`` only."""

from __future__ import annotations


def refuse_bare_import(name: str) -> None:
    """Refuse a top-level folder imported under its bare name (``import planners`` from the
    repository root would give a second copy of every module beside ``joinery.planners``)."""
    if not name.startswith("joinery."):
        raise ImportError(f"{name} is part of Joinery: import joinery.{name}, not {name}")
