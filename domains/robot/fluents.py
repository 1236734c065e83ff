"""The robot domain's fluents (``robot/coarse.lp``, ``robot/fine.lp``): constructors and queries.

The planners trade fluents as plain tuples (``Fluent``: the predicate name, then its
constant arguments; a ``State`` is a frozenset of them). This module is the one place
that knows how the robot domain spells its fluents: the constructors build them, the
``is_*`` tests recognise one, the queries read a state (any collection of fluents) and
the updates return a changed copy, so no task module matches names or positions by hand.

Coarse resolution: ``loc(O,P)`` (robot or thing O is at place P, an area),
``in_hand(R,T)`` (robot R holds thing T), ``grasp_mode(R,G)``. Fine resolution:
``loc_f(O,L)`` (O is at the fine location L), ``in_hand_f(R,X)`` (R holds the part X
of a thing). Places are coarse, locations fine, throughout.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from joinery.planners.result import Fluent

LOC = "loc"
IN_HAND = "in_hand"
GRASP_MODE = "grasp_mode"
LOC_F = "loc_f"
IN_HAND_F = "in_hand_f"


# -- constructors --------------------------------------------------------------
def loc(thing: str, place: str) -> Fluent:
    """``loc(O,P)``: the robot or thing ``thing`` is at the coarse place ``place``."""
    return (LOC, thing, place)


def in_hand(robot: str, thing: str) -> Fluent:
    """``in_hand(R,T)``: ``robot`` holds ``thing``."""
    return (IN_HAND, robot, thing)


def grasp_mode(robot: str, mode: str) -> Fluent:
    """``grasp_mode(R,G)``: ``robot`` grasps in ``mode``."""
    return (GRASP_MODE, robot, mode)


def loc_f(thing: str, location: str) -> Fluent:
    """``loc_f(O,L)``: the robot or thing ``thing`` is at the fine location ``location``."""
    return (LOC_F, thing, location)


def in_hand_f(robot: str, part: str) -> Fluent:
    """``in_hand_f(R,X)``: ``robot`` holds ``part`` (a part of a thing, or a thing without parts)."""
    return (IN_HAND_F, robot, part)


# -- tests ---------------------------------------------------------------------
def is_loc(fluent: Fluent) -> bool:
    return len(fluent) == 3 and fluent[0] == LOC


def is_in_hand(fluent: Fluent) -> bool:
    return len(fluent) == 3 and fluent[0] == IN_HAND


def is_loc_f(fluent: Fluent) -> bool:
    return len(fluent) == 3 and fluent[0] == LOC_F


def is_in_hand_f(fluent: Fluent) -> bool:
    return len(fluent) == 3 and fluent[0] == IN_HAND_F


# -- queries -------------------------------------------------------------------
def place_of(state: Iterable[Fluent], thing: str) -> str | None:
    """The place ``loc`` puts ``thing`` at (None when the state has no ``loc`` for it)."""
    return next((f[2] for f in state if is_loc(f) and f[1] == thing), None)


def held_thing(state: Iterable[Fluent], robot: str) -> str | None:
    """The thing ``robot`` holds by ``in_hand`` (None: its hand is empty)."""
    return next((f[2] for f in state if is_in_hand(f) and f[1] == robot), None)


def held_things(state: Iterable[Fluent]) -> set[str]:
    """Every thing some robot holds by ``in_hand``."""
    return {f[2] for f in state if is_in_hand(f)}


def location_of(state: Iterable[Fluent], thing: str) -> str | None:
    """The fine location ``loc_f`` puts ``thing`` at (None when the state has no ``loc_f`` for it)."""
    return next((f[2] for f in state if is_loc_f(f) and f[1] == thing), None)


def locations(state: Iterable[Fluent]) -> set[tuple[str, str]]:
    """``(thing, location)`` for every ``loc_f`` of the state (the robot's included)."""
    return {(f[1], f[2]) for f in state if is_loc_f(f)}


def things_at(state: Iterable[Fluent], location: str) -> set[str]:
    """Every robot or thing ``loc_f`` puts at ``location``."""
    return {f[1] for f in state if is_loc_f(f) and f[2] == location}


def held_part(state: Iterable[Fluent], robot: str) -> str | None:
    """The part ``robot`` holds by ``in_hand_f`` (None: its hand is empty)."""
    return next((f[2] for f in state if is_in_hand_f(f) and f[1] == robot), None)


# -- updates -------------------------------------------------------------------
def moved(state: Iterable[Fluent], thing: str, place: str) -> set[Fluent]:
    """The fluents of ``state`` with ``thing`` at ``place`` instead of wherever ``loc`` had it."""
    return {f for f in state if not (is_loc(f) and f[1] == thing)} | {loc(thing, place)}


def moved_f(state: Iterable[Fluent], thing: str, location: str) -> set[Fluent]:
    """The fluents of ``state`` with ``thing`` at ``location`` instead of wherever ``loc_f`` had it."""
    return {f for f in state if not (is_loc_f(f) and f[1] == thing)} | {loc_f(thing, location)}


# -- resolutions ---------------------------------------------------------------
def coarse_robot_fluent(fluent: Fluent, area_of: Callable[[str], str],
                        thing_of: Callable[[str], str]) -> Fluent | None:
    """The coarse fluent a fine robot fluent projects onto (the bridge axioms of ``robot/fine.lp``).

    ``loc_f(O,L)`` gives ``loc(O, area_of(L))``, ``in_hand_f(R,X)`` gives
    ``in_hand(R, thing_of(X))``; any other fluent gives None.
    """
    if is_loc_f(fluent):
        return loc(fluent[1], area_of(fluent[2]))
    if is_in_hand_f(fluent):
        return in_hand(fluent[1], thing_of(fluent[2]))
    return None
