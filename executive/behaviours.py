"""The executive's behaviours: observe, plan (outside the tick), execute the fine plan.

Lifecycle (py_trees): ``__init__`` is cheap so a tree renders without a world;
``setup(runtime=...)`` receives the run's ``Runtime``; ``update`` never blocks:
planning runs in a worker thread, each skill advances one control period per tick.
"""

from __future__ import annotations

import logging
import threading
import traceback

import py_trees

from joinery.domains.beams.facts import ROBOT
from joinery.planners.pipeline import Start, plan_task
from joinery.planners.result import Action, PlanResult, PlanStatus
from joinery.skills.api import SkillCall, SkillOutcome

from .observe import mismatches
from .runtime import Runtime

log = logging.getLogger(__name__)

OBSERVED, PLAN = "observed", "plan"


class _Behaviour(py_trees.behaviour.Behaviour):
    def setup(self, **kwargs) -> None:
        self.runtime: Runtime = kwargs["runtime"]
        self.blackboard = self.attach_blackboard_client(name=self.name)
        self._register(self.blackboard)

    def _register(self, blackboard) -> None:
        raise NotImplementedError


class Observe(_Behaviour):
    """Reads the world into the planner's vocabulary (blackboard ``observed``)."""

    def _register(self, blackboard) -> None:
        blackboard.register_key(OBSERVED, access=py_trees.common.Access.WRITE)

    def update(self) -> py_trees.common.Status:
        rt = self.runtime
        self.blackboard.set(OBSERVED, observe_world(rt))
        return py_trees.common.Status.SUCCESS


def observe_world(rt: Runtime) -> Start:
    world = rt.world
    things = (*rt.task.assembly.movable, *rt.task.assembly.pegs)
    return rt.observer.observe({t: world.pose(t) for t in things}, world.gripper_pose(), world.held())


class Plan(_Behaviour):
    """Plans from the observed state in a worker thread; the plan goes on the blackboard."""

    def _register(self, blackboard) -> None:
        blackboard.register_key(OBSERVED, access=py_trees.common.Access.READ)
        blackboard.register_key(PLAN, access=py_trees.common.Access.WRITE)

    def initialise(self) -> None:
        self.result: PlanResult | None = None
        self.error: str | None = None
        start = self.blackboard.get(OBSERVED)
        self.thread = threading.Thread(target=self._plan, args=(start,), name=self.name, daemon=True)
        self.thread.start()

    def _plan(self, start: Start) -> None:
        try:
            self.result = plan_task(self.runtime.task, self.runtime.options, start)
        except Exception:  # reported on the blackboard's behalf, never lost
            self.error = traceback.format_exc()

    def update(self) -> py_trees.common.Status:
        if self.thread.is_alive():
            return py_trees.common.Status.RUNNING
        rt = self.runtime
        if self.error is not None or self.result is None:
            rt.event("error", where="plan", message=self.error)
            return py_trees.common.Status.FAILURE
        result = self.result
        rt.event("plan", status=result.status.value, reason=result.reason, abstract=len(result.abstract),
                 coarse=len(result.coarse), fine=len(result.fine), seconds=result.seconds)
        rt.record.write_plan(result.as_dict())
        rt.progress(f"plan: {result.status.value}, {len(result.fine)} fine actions ({result.seconds.get('total', 0):.2f} s)")
        if result.status is not PlanStatus.SOLVED:
            return py_trees.common.Status.FAILURE
        self.blackboard.set(PLAN, result)
        return py_trees.common.Status.SUCCESS


def _failed(message: str):
    """A skill run that fails at once."""
    return SkillOutcome(False, message)
    yield  # pragma: no cover - makes this a generator


class Execute(_Behaviour):
    """Walks the fine plan: one skill at a time, one control period per tick, then checks
    the world against what the plan expects. FAILURE (so: replan) on a skill failure or
    a mismatch; SUCCESS when the plan is done."""

    def _register(self, blackboard) -> None:
        blackboard.register_key(OBSERVED, access=py_trees.common.Access.READ)
        blackboard.register_key(PLAN, access=py_trees.common.Access.READ)

    def initialise(self) -> None:
        self.plan: PlanResult = self.blackboard.get(PLAN)
        self.index = 0
        self.expected = self.blackboard.get(OBSERVED).fine
        self.run = None
        self.call: SkillCall | None = None

    def update(self) -> py_trees.common.Status:
        rt = self.runtime
        if self.run is None:
            if self.index >= len(self.plan.fine):
                return py_trees.common.Status.SUCCESS
            action = self.plan.fine[self.index]
            if self._needless_push(action):
                rt.event("action_end", action=str(action), step=action.step, status="skipped",
                         message="the beam is aligned: no push needed")
                self._advance(action)
                return py_trees.common.Status.RUNNING
            self._start(action)
        try:
            next(self.run)
        except StopIteration as done:
            return self._finish(done.value if isinstance(done.value, SkillOutcome) else SkillOutcome(False, "no outcome"))
        except Exception as exc:  # a raising skill fails its action, the executive goes on
            return self._finish(SkillOutcome(False, f"skill raised {type(exc).__name__}: {exc}"))
        rt.step_world()
        return py_trees.common.Status.RUNNING

    def _needless_push(self, action: Action) -> bool:
        if action.name != "push":
            return False
        observed = observe_world(self.runtime).fine
        return ("misaligned", action.args[1]) not in observed

    def _advance(self, action: Action) -> None:
        system = self.runtime.task.fine_system
        if system.check(self.expected, action) is None:
            self.expected = system.apply(self.expected, action)
        self.index += 1

    def _start(self, action: Action) -> None:
        rt = self.runtime
        self.call = SkillCall(action.name, action.args)
        rt.event("action_start", action=str(action), step=action.step)
        rt.progress(f"[{rt.world.time:7.1f} s] {action}")
        try:
            self.run = rt.skills.get(action.name).run(rt.skill_context, self.call)
        except Exception as exc:  # an unknown or broken skill fails its action
            self.run = _failed(f"{type(exc).__name__}: {exc}")

    def _finish(self, outcome: SkillOutcome) -> py_trees.common.Status:
        rt = self.runtime
        action = self.plan.fine[self.index]
        self.run = None
        rt.actions_executed += 1
        fault = rt.faults.after(self.call, rt.world, rt.task) if outcome.success else None
        if fault:
            rt.event("fault", action=str(action), message=fault)
        self._advance(action)
        observed = observe_world(rt)
        problems = mismatches(self.expected, observed.fine)
        rt.event("action_end", action=str(action), step=action.step, status="success" if outcome.success else "failure",
                 message=outcome.message)
        rt.event("observation", action=str(action), mismatches=problems,
                 fastened=sorted(f[3] for f in observed.fine if f[0] == "fastened_f"),
                 misaligned=sorted(f[1] for f in observed.fine if f[0] == "misaligned"),
                 held=next((f[2] for f in observed.fine if f[0] == "in_hand_f" and f[1] == ROBOT), None))
        completion = sum(1 for f in observed.fine if f[0] == "fastened_f") / max(1, len(rt.task.assembly.connections))
        if not rt.completion or rt.completion[-1][1] != completion:
            rt.completion.append((rt.world.time, completion))
        if not outcome.success or problems:
            if not outcome.success:
                rt.failures[action.name] = rt.failures.get(action.name, 0) + 1
            rt.progress(f"  {action} {'failed: ' + outcome.message if not outcome.success else 'left the world off plan'}"
                        + (f" ({'; '.join(problems)})" if problems else ""))
            rt.replans += 1
            rt.event("replan", action=str(action), reason=outcome.message if not outcome.success else "; ".join(problems))
            return py_trees.common.Status.FAILURE
        return py_trees.common.Status.RUNNING
