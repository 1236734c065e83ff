"""The general robot domain's actions as a transition system, at either resolution.

``move``, ``pick_up`` and ``putdown`` (``move_f``, ``pick_up_f``, ``putdown_f`` at the fine
layer) mirror ``robot/coarse.lp`` and ``robot/fine.lp``. A task domain's system subclasses
``RobotSystem`` and states only what is its own: the conditions it adds to the shared actions
(``check_move``, ``check_pick_up``, ``check_putdown``), their further effects (``effects``),
and its own actions (``check_own``, ``apply_own``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from joinery.planners.result import Action, Fluent, State

from .fluents import held_part, held_thing, in_hand, in_hand_f, location_of, moved, moved_f, place_of


@dataclass(frozen=True)
class Layer:
    """The robot domain's action names and fluents at one resolution."""

    name: str
    move: str
    pick_up: str
    putdown: str
    where: Callable[[Iterable[Fluent], str], str | None]
    """Where a thing is: its place (coarse) or its location (fine)."""
    held: Callable[[Iterable[Fluent], str], str | None]
    """What the robot holds: the thing (coarse) or the part (fine)."""
    moved: Callable[[Iterable[Fluent], str, str], set[Fluent]]
    in_hand: Callable[[str, str], Fluent]


COARSE = Layer("coarse", "move", "pick_up", "putdown", place_of, held_thing, moved, in_hand)
FINE = Layer("fine", "move_f", "pick_up_f", "putdown_f", location_of, held_part, moved_f, in_hand_f)


class RobotSystem:
    """``check`` and ``apply`` of the robot domain's actions at ``layer`` for ``robot``."""

    layer: Layer = COARSE

    def __init__(self, robot: str):
        self.robot = robot

    def thing_of(self, part: str) -> str:
        """The thing a held part belongs to (every part is its own thing unless a domain says otherwise)."""
        return part

    def carried(self, state: State) -> str | None:
        """The thing the robot carries (None: its hand is empty)."""
        part = self.layer.held(state, self.robot)
        return self.thing_of(part) if part is not None else None

    def check(self, state: State, action: Action) -> str | None:
        """Why ``action`` cannot be executed in ``state`` (None: it can)."""
        args, layer = action.args, self.layer
        if not args or args[0] != self.robot:
            return f"unknown {layer.name} action {action}"
        here = layer.where(state, self.robot)
        if action.name == layer.move and len(args) == 2:
            return self.check_move(state, args[1], here)
        if action.name == layer.pick_up and len(args) == 2:
            held = layer.held(state, self.robot)
            return f"already holding {held}" if held is not None else self.check_pick_up(state, args[1], here)
        if action.name == layer.putdown and len(args) == 2:
            return (f"not holding {args[1]}" if layer.held(state, self.robot) != args[1]
                    else self.check_putdown(state, args[1], here))
        return self.check_own(state, action)

    def apply(self, state: State, action: Action) -> State:
        """The successor of ``state`` after ``action`` (assumed executable)."""
        args, layer = action.args, self.layer
        if action.name == layer.move:
            successor = self.moved(state, args[1])
        elif action.name == layer.pick_up:
            successor = state | {layer.in_hand(self.robot, args[1])}
        elif action.name == layer.putdown:
            successor = state - {layer.in_hand(self.robot, args[1])}
        else:
            return self.apply_own(state, action)
        return self.effects(state, action, successor)

    def moved(self, state: State, where: str) -> State:
        """The robot and what it carries at ``where``."""
        carried = self.carried(state)
        s = self.layer.moved(state, self.robot, where)
        return frozenset(self.layer.moved(s, carried, where) if carried is not None else s)

    def check_move(self, state: State, target: str, here: str | None) -> str | None:
        """Whether the robot may move from ``here`` to ``target`` (a domain states its map)."""
        raise NotImplementedError

    def check_pick_up(self, state: State, target: str, here: str | None) -> str | None:
        """Beyond an empty hand: ``target`` is where the robot is."""
        return None if self.layer.where(state, self.thing_of(target)) == here else f"{target} is not at {here}"

    def check_putdown(self, state: State, target: str, here: str | None) -> str | None:
        """Beyond holding it: nothing (a domain says where things may rest)."""
        return None

    def effects(self, state: State, action: Action, successor: State) -> State:
        """A shared action's further effects in the domain (none by default)."""
        return successor

    def check_own(self, state: State, action: Action) -> str | None:
        """The domain's own actions (none by default)."""
        return f"unknown {self.layer.name} action {action}"

    def apply_own(self, state: State, action: Action) -> State:
        raise NotImplementedError(f"no {self.layer.name} action {action.name} in this domain")
