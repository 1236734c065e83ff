"""Argument checks shared by the built-in skills."""

from __future__ import annotations

from joinery.errors import SkillError

from ..api import SkillCall


def unpack(call: SkillCall, *names: str) -> tuple[str, ...]:
    """The call's arguments, checked against the expected ``names`` (misuse raises)."""
    if len(call.args) != len(names):
        raise SkillError(f"{call}: expected arguments ({', '.join(names)}), got {len(call.args)}")
    return call.args
