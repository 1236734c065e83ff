"""The executive's behaviours: observe, plan (outside the tick), execute the fine plan.

Lifecycle (py_trees): ``__init__`` is cheap so a tree renders without a world;
``setup(runtime=...)`` receives the run's ``Runtime``; ``update`` never blocks:
planning runs in a worker thread, each skill advances one control period per tick.
``terminate`` cleans up: a pre-empted ``Plan`` (status INVALID: the tree stopped, a
``timeout`` decorator fired) cancels its worker and waits for it, so no thread is
left running; a pre-empted ``Execute`` closes the running skill, which gets the
chance to release what it holds (its generator sees ``GeneratorExit``).
"""

from __future__ import annotations

import atexit
import logging
import threading
import traceback
import weakref
from typing import Any

import py_trees
from py_trees.common import Status

from joinery.planners.domain import TaskDomain
from joinery.planners.pipeline import Start, plan_task
from joinery.planners.result import Action, PlanResult, PlanStatus, State
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun

from .runtime import Runtime

log = logging.getLogger(__name__)

OBSERVED, PLAN, PLANNING = "observed", "plan", "planning"
JOIN_SECONDS = 30.0
"""Longest wait for a cancelled planner thread to stop (clingo is interrupted at once)."""


class _Behaviour(py_trees.behaviour.Behaviour):
    def setup(self, **kwargs: Any) -> None:
        self.runtime: Runtime = kwargs["runtime"]
        self.blackboard = self.attach_blackboard_client(name=self.name)
        self._register(self.blackboard)

    def _register(self, blackboard: py_trees.blackboard.Client) -> None:
        raise NotImplementedError


class Observe(_Behaviour):
    """Reads the world into the planner's vocabulary (blackboard ``observed``)."""

    def _register(self, blackboard: py_trees.blackboard.Client) -> None:
        blackboard.register_key(OBSERVED, access=py_trees.common.Access.WRITE)

    def update(self) -> Status:
        rt = self.runtime
        self.blackboard.set(OBSERVED, rt.episode.observe())
        return Status.SUCCESS


_THINKING: weakref.WeakSet[Plan] = weakref.WeakSet()
"""Plan behaviours whose worker thread may still run."""


@atexit.register
def _stop_thinking() -> None:
    """At interpreter exit, cancel and join every planner still thinking (a thread left inside
    clingo when the process ends aborts it)."""
    for plan in list(_THINKING):
        plan.stop_thinking()


class Plan(_Behaviour):
    """Plans from the observed state in a worker thread; the plan goes on the blackboard."""

    def _register(self, blackboard: py_trees.blackboard.Client) -> None:
        blackboard.register_key(OBSERVED, access=py_trees.common.Access.READ)
        blackboard.register_key(PLAN, access=py_trees.common.Access.WRITE)
        blackboard.register_key(PLANNING, access=py_trees.common.Access.WRITE)
        self.thread: threading.Thread | None = None

    def initialise(self) -> None:
        rt = self.runtime
        self.thread = None
        if rt.given_up is not None:  # the same failure again and again: no plan is made (update fails)
            return
        if rt.pending_replan is not None:
            rt.replans += 1
            rt.event("replan", reason=rt.pending_replan)
            rt.pending_replan = None
        self.result: PlanResult | None = None
        self.error: str | None = None
        self.failure = "it gave no result"
        self.cancel = threading.Event()
        start = self.blackboard.get(OBSERVED)
        self.thread = threading.Thread(target=self._plan, args=(start, self.cancel), name=self.name, daemon=True)
        _THINKING.add(self)
        self.thread.start()

    def _plan(self, start: Start, cancel: threading.Event) -> None:
        try:
            self.planning = self.runtime.episode.planning  # the problems as the task is now known; Execute replays
            self.result = plan_task(self.planning, self.runtime.options, start, cancel=cancel)
        except Exception as error:  # reported on the blackboard's behalf, never lost
            self.error = traceback.format_exc()
            self.failure = f"{type(error).__name__}: {error}"

    def update(self) -> Status:
        if self.thread is not None and self.thread.is_alive():
            return Status.RUNNING
        rt = self.runtime
        if rt.given_up is not None:
            return Status.FAILURE
        if self.error is not None or self.result is None:
            rt.internal_errors += 1
            rt.plans_failed += 1
            rt.failed(f"the planner raised {self.failure} (planning {rt.origin})")
            rt.event("error", where="plan", message=self.error)
            return Status.FAILURE
        result = self.result
        rt.event("plan", status=result.status.value, reason=result.reason, abstract=len(result.abstract),
                 coarse=len(result.coarse), fine=len(result.fine), seconds=result.seconds)
        rt.record.write_plan(result.as_dict())
        rt.progress(f"plan: {result.status.value}, {len(result.fine)} fine actions "
                    f"({result.seconds.get('total', 0):.2f} s)")
        if result.status is not PlanStatus.SOLVED:
            rt.plans_failed += 1
            rt.failed(f"no plan ({result.status.value}: {result.reason})")
            return Status.FAILURE
        self.blackboard.set(PLAN, result)
        self.blackboard.set(PLANNING, self.planning)
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        """Cancel a planner still thinking (pre-emption) and wait for its thread."""
        if self.stop_thinking():
            log.info("%s: planning cancelled (%s)", self.name, new_status.value)

    def stop_thinking(self) -> bool:
        """Cancel the worker if it still runs and join it; whether there was one to stop."""
        thread = self.thread
        _THINKING.discard(self)
        if thread is None or not thread.is_alive():
            return False
        self.cancel.set()
        thread.join(JOIN_SECONDS)
        if thread.is_alive():
            log.error("%s: the planner thread did not stop within %.0f s of its cancellation", self.name,
                      JOIN_SECONDS)
        return True


def _failed(message: str) -> SkillRun:
    """A skill run that fails at once."""
    return SkillOutcome(False, message)
    yield  # pragma: no cover - makes this a generator


class Execute(_Behaviour):
    """Walks the fine plan: one skill at a time, one control period per tick, then checks
    the world against what the plan expects. FAILURE (so: replan) on a skill failure or
    a mismatch; SUCCESS when the plan is done."""

    def _register(self, blackboard: py_trees.blackboard.Client) -> None:
        blackboard.register_key(OBSERVED, access=py_trees.common.Access.READ)
        blackboard.register_key(PLAN, access=py_trees.common.Access.READ)
        blackboard.register_key(PLANNING, access=py_trees.common.Access.READ)
        self.run: SkillRun | None = None

    def initialise(self) -> None:
        self.plan: PlanResult = self.blackboard.get(PLAN)
        self.planning: TaskDomain = self.blackboard.get(PLANNING)
        self.index = 0
        self.expected: State = self.blackboard.get(OBSERVED).fine
        self.run = None
        self.call: SkillCall | None = None

    def update(self) -> Status:
        rt = self.runtime
        if self.run is None:
            if self.index >= len(self.plan.fine):
                return Status.SUCCESS
            action = self.plan.fine[self.index]
            reason = rt.episode.needless(action)
            if reason is not None:
                rt.event("action_end", action=str(action), step=action.step, status="skipped", message=reason)
                self._advance(action)
                return Status.RUNNING
            self._start(action)
        assert self.run is not None
        try:
            next(self.run)
        except StopIteration as done:
            outcome = done.value if isinstance(done.value, SkillOutcome) else SkillOutcome(False, "no outcome")
            return self._finish(outcome)
        except Exception as exc:  # a raising skill fails its action, the executive goes on
            return self._finish(self._raised(exc))
        rt.step_world()
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Close a skill still running when the node is pre-empted, so that it can let go."""
        if self.run is not None:
            run, self.run = self.run, None
            try:
                run.close()
            except Exception:
                log.exception("%s: %s raised while being interrupted", self.name, self.call)
            self.runtime.event("action_end", action=str(self.call), status="interrupted",
                               message=f"stopped ({new_status.value})")

    def _raised(self, exc: Exception) -> SkillOutcome:
        """The failure of a skill that raised: its plugin named, its traceback in the record."""
        rt, call = self.runtime, self.call
        assert call is not None
        where = rt.skills.where(call.name, rt.domain)
        rt.event("error", where="skill", skill=call.name, plugin=where, message=traceback.format_exc())
        return SkillOutcome(False, f"skill {call.name} ({where}) raised {type(exc).__name__}: {exc}")

    def _advance(self, action: Action) -> None:
        """What the plan expects after ``action``, by the problems it was planned with."""
        system = self.planning.fine_system
        problem = system.check(self.expected, action)
        if problem is None:
            self.expected = system.apply(self.expected, action)
        else:
            log.warning("%s: %s does not apply to the expected state (%s)", self.name, action, problem)
        self.index += 1

    def _start(self, action: Action) -> None:
        rt = self.runtime
        self.call = SkillCall(action.name, action.args)
        rt.event("action_start", action=str(action), step=action.step)
        rt.progress(f"[{rt.world.time:7.1f} s] {action}")
        try:
            self.run = rt.skills.get(action.name, rt.domain).run(rt.episode.skill_context, self.call)
        except Exception as exc:  # an unknown or broken skill fails its action
            self.run = _failed(f"{type(exc).__name__}: {exc}")

    def _finish(self, outcome: SkillOutcome) -> Status:
        """Record the action's end, check the world against the plan; FAILURE means replan."""
        action = self.plan.fine[self.index]
        self.run = None
        self.runtime.actions_executed += 1
        self._inject_fault(action, outcome)
        self._advance(action)
        problems = self._observe(action, outcome)
        if outcome.success and not problems:
            return Status.RUNNING
        self._note_failure(action, outcome, problems)
        return Status.FAILURE

    def _inject_fault(self, action: Action, outcome: SkillOutcome) -> None:
        rt, call = self.runtime, self.call
        assert call is not None
        fault = rt.faults.after(call, rt.episode) if outcome.success else None
        if fault:
            rt.failures[action.name] = rt.failures.get(action.name, 0) + 1
            rt.event("fault", action=str(action), message=fault)

    def _observe(self, action: Action, outcome: SkillOutcome) -> list[str]:
        """Observe the world after the action; what differs from what the plan expects."""
        rt = self.runtime
        observed = rt.episode.observe().fine
        problems = rt.episode.mismatches(self.expected, observed)
        rt.event("action_end", action=str(action), step=action.step, status="success" if outcome.success else "failure",
                 message=outcome.message, **({"data": outcome.data} if outcome.data else {}))
        rt.event("observation", action=str(action), mismatches=problems, **rt.episode.describe(observed))
        rt.note_completion(rt.episode.progress(observed).completion)
        return problems

    def _note_failure(self, action: Action, outcome: SkillOutcome, problems: list[str]) -> None:
        """Count the failure; the next planning attempt is the replan (``Plan.initialise``)."""
        rt = self.runtime
        if not outcome.success:
            rt.failures[action.name] = rt.failures.get(action.name, 0) + 1
        what = "failed: " + outcome.message if not outcome.success else "left the world off plan"
        why = f"{action} {what}" + (f" ({'; '.join(problems)})" if problems else "")
        rt.progress(f"  {why}")
        rt.failed(why, repeatable=not outcome.success)

