"""The integrated task–motion loop (IDTMP, after the seed's reference [1]).

    loop:
        plan ← the task planner's next plan (at the current horizon, honouring every
               constraint added so far)
        no plan at any horizon up to the largest → fail (no plan within the steps)
        the horizon grew → clear the refinement cache, grow the motion time budget
        refine plan's operators in order through the semantics (cached prefixes reused)
        operator k failed → add a constraint (horizon scope), go on with the next plan
        verify the refined plan (task validator, limits, 1 cm collision re-check)
        verification failed at operator k → drop its refinement, constrain it, go on
        return the plan

Motion-failure constraints (:mod:`tmkit.tmp.constraints`) are scoped to the horizon:
the task planner drops them when the horizon grows, so a failed operator comes back
and is refined again, with a larger motion time budget and fresh random seeds. That
is what makes the loop probabilistically complete (docs/completeness.md).

The loop stops when the run's time budget runs out (``TIMED_OUT``), when the cancel
token is cancelled (``CANCELED``: the task planner is interrupted and motion planners
stop within milliseconds), or on a bug in the semantics (a
:class:`~tmkit.semantics.errors.SemanticsError` propagates).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

from tmkit.motion import CancelToken, MotionCancelledError, MotionPlanner, MotionSettings
from tmkit.motion.models import ModelCache
from tmkit.semantics.context import RefinementContext
from tmkit.semantics.errors import RefinementError
from tmkit.task.constraints import Constraint, Scope, forbid_plan
from tmkit.task.model import Problem
from tmkit.task.planner import PlanningSession
from tmkit.task.plans import Operator, Plan, PlanStatus
from tmkit.tmp.cache import RefinementCache, prefix_key
from tmkit.tmp.constraints import failure_constraint
from tmkit.tmp.options import TmpOptions
from tmkit.tmp.outcome import Outcome
from tmkit.tmp.problem import TmpProblem
from tmkit.tmp.progress import Phase, Progress, ProgressSink
from tmkit.tmp.refine import PlanRefiner, RefinedStep, RefinementFailed
from tmkit.tmp.statistics import Counters
from tmkit.tmp.verify import verify_refined

#: How many of the latest refinement failures a result reports.
FAILURES_KEPT = 5


@dataclass(frozen=True)
class LoopResult:
    """How the loop ended; ``steps`` and ``task_plan`` on ``SUCCESS``."""

    outcome: Outcome
    message: str
    steps: tuple[RefinedStep, ...] = ()
    task_plan: Plan | None = None
    failures: tuple[str, ...] = ()


def _ignore_operator(operator: Operator, index: int) -> None:
    """What the refiner calls after the run."""


class _StopError(Exception):
    """Ends the loop with an outcome (internal)."""

    def __init__(self, outcome: Outcome, message: str) -> None:
        super().__init__(message)
        self.outcome = outcome
        self.message = message


class TaskMotionLoop:
    """One run of the loop (see the module docstring); :meth:`run` once."""

    def __init__(
        self,
        tmp: TmpProblem,
        problem: Problem,
        session: PlanningSession,
        options: TmpOptions,
        *,
        planner: MotionPlanner,
        cancel: CancelToken,
        progress: ProgressSink,
        counters: Counters,
        started: float,
    ) -> None:
        self.tmp = tmp
        self.problem = problem
        self.session = session
        self.options = options
        self.cancel = cancel
        self.progress = progress
        self.counters = counters
        self.started = started
        self.deadline = None if options.time_budget is None else started + options.time_budget
        settings = MotionSettings(
            planner=options.motion_planner,
            timeout=options.motion_timeout,
            seed=options.seed,
            verify=False,  # every plan is verified whole before it is returned
        )
        self.context = RefinementContext(planner, settings, cancel)
        self.models: ModelCache = planner.models
        self.cache = RefinementCache(options.cache_capacity) if options.cache else None
        self.refiner = PlanRefiner(
            problem,
            tmp.semantics,
            tmp.start_scene,
            tmp.start_config,
            self.context,
            self.cache,
            counters,
            self._before_operator,
        )
        self.failures: deque[str] = deque(maxlen=FAILURES_KEPT)
        self.growths = 0
        self.timeout = options.motion_timeout
        counters.motion_timeout = self.timeout

    # ------------------------------------------------------------------ reporting
    def _elapsed(self) -> float:
        return time.monotonic() - self.started

    def report(self, phase: Phase, action: str = "", note: str = "") -> None:
        c = self.counters
        self.progress(
            Progress(
                phase,
                c.horizon,
                c.task_plans,
                c.refinements_tried,
                c.refinements_failed,
                c.cache_hits,
                action,
                self._elapsed(),
                note,
            )
        )

    def _remaining(self) -> float | None:
        if self.cancel.cancelled:
            raise _StopError(Outcome.CANCELED, "canceled")
        if self.deadline is None:
            return None
        left = self.deadline - time.monotonic()
        if left <= 0.0:
            raise _StopError(
                Outcome.TIMED_OUT, f"the time budget of {self.options.time_budget:g} s ran out"
            )
        return left

    def _before_operator(self, operator: Operator, index: int) -> None:
        left = self._remaining()
        timeout = self.timeout if left is None else max(1e-3, min(self.timeout, left))
        if timeout != self.context.settings.timeout:
            self.context.with_timeout(timeout)
        self.report(Phase.MOTION, str(operator))

    def _constrain(self, constraint: Constraint) -> None:
        self.session.add_constraint(constraint, Scope.HORIZON)
        self.counters.constraints += 1

    def _last_failures(self) -> str:
        if not self.failures:
            return ""
        return "; last refinement failures: " + " | ".join(self.failures)

    # ------------------------------------------------------------------ the loop
    def run(self) -> LoopResult:
        try:
            with self.cancel.on_cancel(self.session.cancel):
                return self._loop()
        except _StopError as stop:
            why = "" if stop.outcome is Outcome.CANCELED else self._last_failures()
            return LoopResult(stop.outcome, stop.message + why, failures=tuple(self.failures))
        except MotionCancelledError:
            return LoopResult(Outcome.CANCELED, "canceled", failures=tuple(self.failures))
        finally:
            # The refiner calls back into the loop: drop that reference cycle now, so that
            # the run's scene graphs, models and cache are freed when the caller drops it.
            self.refiner.before_operator = _ignore_operator

    def _loop(self) -> LoopResult:
        horizon: int | None = None
        failed_plans: set[tuple[int, tuple[tuple[str, ...], ...]]] = set()
        while True:
            left = self._remaining()
            self.report(Phase.TASK)
            result = self.session.next_plan(time_budget=left)
            self.counters.task_time += result.seconds
            self.counters.horizon = result.horizon
            if result.status is not PlanStatus.FOUND or result.plan is None:
                raise self._no_plan(result.status, result.message)
            plan = result.plan
            self.counters.task_plans += 1
            if horizon is not None and plan.horizon > horizon:
                self._grow()
            horizon = plan.horizon
            key = (plan.horizon, prefix_key(plan.operators))
            if key in failed_plans:  # the last constraint did not exclude it: make sure
                self._constrain(forbid_plan(plan))
            self.report(Phase.TASK, note=f"plan of {len(plan)} operators")
            refined = self.refiner.refine(plan)
            if isinstance(refined, RefinementFailed):
                failed_plans.add(key)
                self._on_failure(plan, refined)
                continue
            if not self.options.verify:
                return LoopResult(
                    Outcome.SUCCESS, "planned (not verified)", refined, plan, tuple(self.failures)
                )
            if self._verified(plan, refined):
                return LoopResult(
                    Outcome.SUCCESS, "planned and verified", refined, plan, tuple(self.failures)
                )
            failed_plans.add(key)

    def _grow(self) -> None:
        """The horizon grew: the horizon's constraints are gone (the task planner dropped
        them); every refinement is sampled afresh, with more time."""
        self.growths += 1
        if self.cache is not None:
            self.cache.clear()
        self.timeout = self.options.motion_timeout_after(self.growths)
        self.counters.motion_timeout = self.timeout
        self.context.with_timeout(self.timeout)

    def _on_failure(self, plan: Plan, failed: RefinementFailed) -> None:
        operator = plan.steps[failed.index].operator
        self.failures.append(f"{operator}: {failed.error.message}")
        chosen = failure_constraint(
            self.options.constraint,
            self.problem,
            self.tmp.semantics,
            plan,
            failed.index,
            failed.error,
            failed.scene,
        )
        self._constrain(chosen.constraint)
        self.report(Phase.MOTION, str(operator), f"failed; forbidding {chosen.description}")

    def _verified(self, plan: Plan, steps: tuple[RefinedStep, ...]) -> bool:
        self.report(Phase.VERIFY)
        began = time.monotonic()
        try:
            verification = verify_refined(
                self.problem,
                self.tmp.start_scene,
                self.tmp.start_config,
                steps,
                models=self.models,
                cancel=self.cancel,
            )
        finally:
            self.counters.verify_time += time.monotonic() - began
        if verification.ok:
            return True
        index = verification.failed_step if verification.failed_step is not None else 0
        self.counters.verification_failures += 1
        self.failures.append(f"verification: {verification.message}")
        if self.cache is not None:
            self.cache.evict_from(prefix_key(plan.operators[: index + 1]))
        error = RefinementError(f"the plan failed verification: {verification.message}")
        scene = steps[index].fragment.initial_scene
        chosen = failure_constraint(
            self.options.constraint, self.problem, self.tmp.semantics, plan, index, error, scene
        )
        self._constrain(chosen.constraint)
        self.report(Phase.VERIFY, note=f"failed: {verification.message}")
        return False

    def _no_plan(self, status: PlanStatus, message: str) -> _StopError:
        if status is PlanStatus.CANCELED:
            return _StopError(Outcome.CANCELED, "canceled")
        if status is PlanStatus.TIMED_OUT:
            budget = self.options.time_budget
            return _StopError(
                Outcome.TIMED_OUT, f"the time budget of {budget:g} s ran out" if budget else message
            )
        if status is PlanStatus.UNSOLVABLE:
            return _StopError(Outcome.UNREACHABLE_GOAL, f"the task goal is unreachable: {message}")
        steps = self.options.max_steps
        if self.counters.task_plans == 0:
            return _StopError(
                Outcome.NO_PLAN_WITHIN_STEPS, f"the task has no plan within {steps} steps"
            )
        return _StopError(
            Outcome.NO_PLAN_WITHIN_STEPS,
            f"no task plan within {steps} steps could be refined into motion "
            f"({self.counters.task_plans} task plans tried)",
        )
