"""Tool Tidy's own fluents (``abstract.lp``, ``coarse.lp``, ``fine.lp``): constructors and queries.

The robot's fluents (``loc``, ``in_hand``, ``loc_f``, ``in_hand_f``) come from
``joinery.domains.robot.fluents``. This domain adds, as the plain tuples the planners trade:

- ``perceived(W)``: the workbench W has been perceived (abstract, coarse; at the fine
  resolution it is the bridge of ``seen(V)`` for every view pose V of W);
- ``seen(V)``: the workbench was looked at from the view pose V (fine);
- ``uncertain(T)``: T's perceived class needs a second look before T is picked up;
- ``grasped_for(T,U)``: T is held for the purpose U (``stow`` or ``handover``);
- ``stowed(T)``: T rests in its own pocket; ``handed(T)``: the person holds T.
"""

from __future__ import annotations

from collections.abc import Iterable

from joinery.planners.result import Fluent

STOW = "stow"
HANDOVER = "handover"
PURPOSES = (STOW, HANDOVER)
TASK_FLUENTS = frozenset({"perceived", "uncertain", "grasped_for", "stowed", "handed"})
"""The task fluents of the coarse resolution besides the robot's (``loc``, ``in_hand``)."""
ABSTRACT_FLUENTS = frozenset({"perceived", "stowed", "handed"})


def perceived(workbench: str) -> Fluent:
    return ("perceived", workbench)


def seen(view: str) -> Fluent:
    return ("seen", view)


def uncertain(tool: str) -> Fluent:
    return ("uncertain", tool)


def grasped_for(tool: str, purpose: str) -> Fluent:
    return ("grasped_for", tool, purpose)


def stowed(tool: str) -> Fluent:
    return ("stowed", tool)


def handed(tool: str) -> Fluent:
    return ("handed", tool)


def purpose_of(state: Iterable[Fluent], tool: str) -> str | None:
    """The purpose ``tool`` is held for (None: it is not held for one)."""
    return next((f[2] for f in state if f[0] == "grasped_for" and f[1] == tool), None)


def done(state: Iterable[Fluent], tool: str) -> bool:
    """Whether ``tool`` is stowed or handed over."""
    return any(f in (stowed(tool), handed(tool)) for f in state)
