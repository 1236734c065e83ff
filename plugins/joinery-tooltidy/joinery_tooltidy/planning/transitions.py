"""Tool Tidy's transition systems in plain Python, independent of the ASP programs.

They mirror ``abstract.lp``, ``coarse.lp`` (with ``robot/coarse.lp``) and ``fine.lp``
(with ``robot/fine.lp``) rule for rule and validate every plan by replay: ``check``
says why an action cannot be executed (None when it can), ``apply`` gives the
successor, ``FineSystem.project`` the coarse state of a fine one (bridge axioms).
"""

from __future__ import annotations

from joinery.domains.robot.fluents import (
    coarse_robot_fluent,
    held_part,
    held_thing,
    in_hand,
    in_hand_f,
    loc_f,
    location_of,
    place_of,
)
from joinery.domains.robot.transitions import FINE, RobotSystem
from joinery.planners.result import Action, Fluent, State

from .fluents import PURPOSES, STOW, TASK_FLUENTS, done, grasped_for, handed, perceived, purpose_of, seen, stowed
from .fluents import uncertain as uncertain_f
from .model import BOARD, PERSON, PLACES, ROBOT, WORKBENCH, TidyModel


class AbstractSystem:
    """States are sets of perceived(W), stowed(T), handed(T)."""

    def __init__(self, model: TidyModel):
        self.model = model

    def check(self, state: State, action: Action) -> str | None:
        if len(action.args) != 1:
            return f"unknown abstract action {action}"
        (arg,) = action.args
        if action.name == "perceive":
            return None if arg == WORKBENCH and perceived(arg) not in state else f"cannot perceive {arg}"
        if perceived(WORKBENCH) not in state:
            return "the workbench is not perceived yet"
        if action.name == "stow":
            return None if arg in self.model.stow_goals and stowed(arg) not in state else f"{arg} is no tool to stow"
        if action.name == "hand_over":
            return (None if arg in self.model.handover_goals and handed(arg) not in state
                    else f"{arg} is no tool to hand over")
        return f"unknown abstract action {action}"

    def apply(self, state: State, action: Action) -> State:
        (arg,) = action.args
        added = {"perceive": perceived, "stow": stowed, "hand_over": handed}[action.name](arg)
        return state | {added}


class CoarseSystem(RobotSystem):
    """The robot domain's move; perceive, identify, pick_up_for, stow, hand_over over the task fluents."""

    def __init__(self, model: TidyModel):
        super().__init__(ROBOT)
        self.model = model

    def check_move(self, state: State, target: str, here: str | None) -> str | None:
        return None if target in PLACES and target != here else f"{target} is not next to {here}"

    def check_pick_up(self, state: State, target: str, here: str | None) -> str | None:
        return f"{target} is picked up for a purpose (pick_up_for)"

    def check_putdown(self, state: State, target: str, here: str | None) -> str | None:
        return f"{target} is stowed or handed over, never put down"

    def check_own(self, state: State, action: Action) -> str | None:
        args = action.args
        here = place_of(state, ROBOT)
        held = held_thing(state, ROBOT)
        tools = self.model.tool_names
        if action.name == "perceive" and len(args) == 2:
            if args[1] != WORKBENCH or here != WORKBENCH:
                return f"cannot perceive {args[1]} from {here}"
            return "already holding a tool" if held else ("already perceived" if perceived(WORKBENCH) in state
                                                          else None)
        if action.name in ("identify", "pick_up_for") and len(args) == 2 + (action.name == "pick_up_for"):
            tool = args[1]
            if tool not in tools:
                return f"{tool} is no observed tool"
            if held is not None:
                return f"already holding {held}"
            if place_of(state, tool) != here:
                return f"{tool} is not at {here}"
            if action.name == "identify":
                return None if uncertain_f(tool) in state else f"{tool} is not uncertain"
            if args[2] not in PURPOSES:
                return f"unknown purpose {args[2]}"
            if uncertain_f(tool) in state:
                return f"{tool} is not identified yet"
            return f"{tool} is done" if done(state, tool) else None
        if action.name == "stow" and len(args) == 3:
            tool, pocket = args[1], args[2]
            if self.model.own_pocket.get(tool) != pocket:
                return f"{pocket} is not the pocket of {tool}"
            if held != tool or purpose_of(state, tool) != STOW:
                return f"not holding {tool} to stow it"
            return None if here == BOARD else f"cannot stow at {here}"
        if action.name == "hand_over" and len(args) == 2:
            tool = args[1]
            if held != tool or purpose_of(state, tool) != "handover":
                return f"not holding {tool} to hand it over"
            return None if here == PERSON else f"cannot hand over at {here}"
        return f"unknown coarse action {action}"

    def apply_own(self, state: State, action: Action) -> State:
        args = action.args
        s = set(state)
        if action.name == "perceive":
            s.add(perceived(args[1]))
        elif action.name == "identify":
            s.discard(uncertain_f(args[1]))
        elif action.name == "pick_up_for":
            s |= {in_hand(ROBOT, args[1]), grasped_for(args[1], args[2])}
        elif action.name in ("stow", "hand_over"):
            tool = args[1]
            purpose = "stow" if action.name == "stow" else "handover"
            s -= {in_hand(ROBOT, tool), grasped_for(tool, purpose)}
            s.add(stowed(tool) if action.name == "stow" else handed(tool))
        return frozenset(s)


class FineSystem(RobotSystem):
    """The robot domain's move_f; look_f, identify_f, pick_up_for_f, stow_f, hand_over_f; ``project``
    gives the coarse state."""

    layer = FINE

    def __init__(self, model: TidyModel):
        super().__init__(ROBOT)
        self.model = model

    def _area(self, location: str) -> str:
        return self.model.locations[location].area

    def project(self, state: State) -> State:
        """The robot domain's bridge axioms, the task fluents as they are, perceived(W) from every view seen."""
        out: set[Fluent] = {c for f in state if (c := coarse_robot_fluent(f, self._area, str)) is not None}
        out |= {f for f in state if f[0] in TASK_FLUENTS}
        if all(seen(v) in state for v in self.model.views):
            out.add(perceived(WORKBENCH))
        return frozenset(out)

    def check_move(self, state: State, target: str, here: str | None) -> str | None:
        return None if target in self.model.neighbours.get(here or "", ()) else f"{target} is not next to {here}"

    def check_pick_up(self, state: State, target: str, here: str | None) -> str | None:
        return f"{target} is picked up for a purpose (pick_up_for_f)"

    def check_putdown(self, state: State, target: str, here: str | None) -> str | None:
        return f"{target} is stowed or handed over, never put down"

    def check_own(self, state: State, action: Action) -> str | None:
        args = action.args
        model = self.model
        here = location_of(state, ROBOT)
        held = held_part(state, ROBOT)
        if action.name == "look_f" and len(args) == 2:
            view = args[1]
            if view not in model.views or here != view:
                return f"not at the view pose {view}"
            return "holding a tool" if held else ("already seen" if seen(view) in state else None)
        if action.name in ("identify_f", "pick_up_for_f") and len(args) == 2 + (action.name == "pick_up_for_f"):
            tool = args[1]
            if tool not in model.tool_names:
                return f"{tool} is no observed tool"
            if held is not None:
                return f"already holding {held}"
            lies = location_of(state, tool)
            if action.name == "identify_f":
                if lies is None or here != model.above(lies.removeprefix("at_")) or not lies.startswith("at_"):
                    return f"not above {tool}"
                return None if uncertain_f(tool) in state else f"{tool} is not uncertain"
            if lies != here:
                return f"{tool} is not at {here}"
            if args[2] not in PURPOSES:
                return f"unknown purpose {args[2]}"
            if uncertain_f(tool) in state:
                return f"{tool} is not identified yet"
            return f"{tool} is done" if done(state, tool) else None
        if action.name == "stow_f" and len(args) == 3:
            tool, pocket = args[1], args[2]
            if model.own_pocket.get(tool) != pocket:
                return f"{pocket} is not the pocket of {tool}"
            if held != tool or purpose_of(state, tool) != STOW:
                return f"not holding {tool} to stow it"
            return None if here == model.target(pocket) else f"not at the target of {pocket}"
        if action.name == "hand_over_f" and len(args) == 2:
            tool = args[1]
            if held != tool or purpose_of(state, tool) != "handover":
                return f"not holding {tool} to hand it over"
            return None if here == "handover" else "not at the handover pose"
        return f"unknown fine action {action}"

    def apply_own(self, state: State, action: Action) -> State:
        args = action.args
        s = set(state)
        if action.name == "look_f":
            s.add(seen(args[1]))
        elif action.name == "identify_f":
            s.discard(uncertain_f(args[1]))
        elif action.name == "pick_up_for_f":
            s |= {in_hand_f(ROBOT, args[1]), grasped_for(args[1], args[2])}
        elif action.name in ("stow_f", "hand_over_f"):
            tool = args[1]
            purpose = "stow" if action.name == "stow_f" else "handover"
            s -= {in_hand_f(ROBOT, tool), grasped_for(tool, purpose)}
            s.add(stowed(tool) if action.name == "stow_f" else handed(tool))
            if action.name == "stow_f":  # the hand ends above the pocket, from where it looked in
                s = (s - {loc_f(ROBOT, self.model.target(args[2]))}) | {loc_f(ROBOT, self.model.above(args[2]))}
        return frozenset(s)
