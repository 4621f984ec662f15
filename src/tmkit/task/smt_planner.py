"""The incremental SMT task planner (z3 in process), behind :class:`TaskPlanner`.

One solver per session, kept for the session's life:

* The initial state and the transition relation of each step are asserted once, at the
  base level, as the horizon deepens (with the task's binary invariants for each new
  state); they are never retracted.
* The goal at the current horizon ``h`` is asserted inside a ``push`` scope and checked;
  when that is unsatisfiable the scope is popped and ``h`` grows by one.
* Constraints of scope ``HORIZON`` are asserted inside the goal scope, so they vanish with
  it when the horizon grows (failed operators are retried at the next horizon: see
  :mod:`tmkit.task.constraints`). ``PERMANENT`` constraints are asserted inside the scope
  when added, and at the base level (for every step, present and future) from the next
  horizon on.

Why a scope and not an assumption literal per horizon (which would keep the lemmas
learned under the goal): those lemmas all mention the retired goal and help no later
horizon, while a goal asserted as hard facts lets the solver simplify with it. Measured
in CPU time (hanoi 3-4, blocks 7 and 9, grid 4, delivery 3; three alternates each),
guarding the goal and the horizon's constraints with an assumption instead made the
worst alternate / first plan worse on every problem (hanoi-4 1.7-2.0× against
0.95-1.0×), and hanoi-4's first plan 1.5-1.75× slower. At one horizon the scope is never
popped, so alternates there keep everything the solver learned.

Every plan is simulated on the ground task and checked against the active
constraints before it is returned; a plan that only the parallel linearization makes
violate one (a forbidden action sequence grouped differently, a state formula broken
inside a step) is blocked exactly and the solver asked again. Redundant actions
(detours such as picking a block up and putting it back) are then eliminated as long
as the plan stays within the constraints.

The solver runs in its own z3 context, so sessions in different threads do not share
state, and :meth:`SmtSession.cancel` interrupts that context only. The same problem and
options give the same plans (z3 is deterministic for the same input and seed; nothing
here depends on hash order).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import z3

from tmkit.task.constraints import Constraint, ForbidPlan, Occurrence, Scope
from tmkit.task.errors import TaskError
from tmkit.task.ground_constraints import (
    GroundConstraint,
    GroundForbid,
    GroundForbidPlan,
    GroundStateFormula,
    Spelling,
    TaskNames,
    eliminate_redundant,
    make_plan,
    resolve,
    simulate,
    violated,
)
from tmkit.task.ground_model import GConst, GroundTask, GState, goal_holds
from tmkit.task.invariants import Invariants, binary_invariants
from tmkit.task.model import Problem
from tmkit.task.pipeline import StageClock, Statistics, ground_problem
from tmkit.task.planner import PlannerOptions
from tmkit.task.plans import Plan, PlanResult, PlanStatus
from tmkit.task.smt_constraints import (
    TEMPLATE_STEP,
    block_assignment,
    forbid_sequence_text,
    forbid_sequential_plan,
    forbid_template,
    invariant_template,
    state_step_texts,
    state_text,
)
from tmkit.task.smt_encoding import ENCODINGS, Encoder
from tmkit.task.smt_text import state_view
from tmkit.task.step_order import step_order

#: Conflicts before the SAT core first garbage-collects its learned clauses (z3's default
#: is 20000). Deepening runs one long-lived solver through many checks, and with the
#: default its later checks ran 2-3.5x slower than the same check in a fresh solver
#: (Hanoi 5, horizons 10-16). Collecting from 100 conflicts on made Hanoi 5's first plan
#: 3-4x faster (17.7 s -> 4.8-6 s, each horizon now faster than a fresh solver's) and
#: left problems solved in fewer conflicts as they were (measured: bench_task).
GC_INITIAL_CONFLICTS = 100


def solver_in(context: z3.Context, seed: int) -> z3.Solver:
    """The session's solver: finite domains (``QF_FD``), seeded, blind to SIGINT (z3
    would otherwise take a Ctrl-C during a check as its own interrupt, end the check as
    "unknown" and keep it from the process, whose handler, as ``tmkit plan``'s, cancels),
    and collecting learned clauses early (:data:`GC_INITIAL_CONFLICTS`)."""
    solver = z3.SolverFor("QF_FD", ctx=context)
    solver.set("random_seed", seed)
    solver.set("ctrl_c", False)
    solver.set("sat.gc.initial", GC_INITIAL_CONFLICTS)
    return solver


#: How often :meth:`SmtSession.cancel` re-sends the interrupt while a check runs, s.
INTERRUPT_PERIOD = 0.01


@dataclass
class _Active:
    """A constraint in force: its ground form, scope, and how far it is at the base level."""

    constraint: GroundConstraint
    scope: Scope
    based_until: int = 0  # steps (and states) whose clauses are asserted at the base level


class SmtPlanner:
    """Starts :class:`SmtSession` s."""

    name = "smt"

    def start(self, problem: Problem, options: PlannerOptions) -> SmtSession:
        return SmtSession(problem, options)


class SmtSession:
    def __init__(
        self, problem: Problem, options: PlannerOptions, task: GroundTask | None = None
    ) -> None:
        if options.encoding not in ENCODINGS:
            raise TaskError(
                f"unknown encoding '{options.encoding}'", expected=f"one of: {', '.join(ENCODINGS)}"
            )
        if options.max_steps < 0:
            raise TaskError(f"max_steps must be at least 0, got {options.max_steps}")
        self.options = options
        self._clock = StageClock()
        if task is None:
            task, stats = ground_problem(problem)
            self._clock.add(stats.stages)
        self._task = task
        self._names = TaskNames(task)
        self._spelling = Spelling.of(task)
        self._forbid_templates: dict[GroundForbid, str] = {}  # rendered once, for any step
        with self._clock.stage("encode") as counts:
            self._invariants: Invariants = binary_invariants(task)
            self._invariant_template: str | None = None
            order = step_order(task) if options.encoding == "parallel" else None
            self._encoder = Encoder(task, options.encoding, order)
            counts.update(
                invariants=len(self._invariants.clauses),
                invariant_rounds=self._invariants.iterations,
            )
            self._context = z3.Context()
            self._solver = solver_in(self._context, options.seed)
            self._solver.from_string(self._encoder.initial())
            self._solver.from_string(self._invariant_text(0))
        self._readouts: list[z3.BitVecRef] = []
        self._steps = 0
        self._horizon = 0
        self._open = False
        self._active: list[_Active] = []
        self._last_plan: Plan | None = None
        self._constrained = False
        self._plans = 0
        self._checks = 0
        self._fresh = 0
        self._cancelled = threading.Event()
        self._checking = threading.Event()
        self._interrupter: threading.Thread | None = None  # one at a time, however often cancelled
        self._interrupter_lock = threading.Lock()
        self._unsolvable = task.goal == GConst(False)

    # --- the PlanningSession protocol ------------------------------------------------
    @property
    def task(self) -> GroundTask:
        return self._task

    @property
    def horizon(self) -> int:
        return min(self._horizon, self.options.max_steps)

    @property
    def statistics(self) -> Statistics:
        return self._clock.statistics()

    def cancel(self) -> None:
        """Cancel from any thread; returns at once. A check that runs is interrupted again
        every :data:`INTERRUPT_PERIOD` until it returns: z3 polls for interrupts only in
        some phases (a long preprocessing of new clauses can miss the first ones). One
        thread does that, however often this is called.

        No check escapes: this sets the flag before it looks for a running check, and
        :meth:`_check` marks its check running before it looks at the flag. The thread
        decides to end under the lock that this takes, so a thread seen here is one that
        will still see the next check."""
        self._cancelled.set()
        with self._interrupter_lock:
            if self._checking.is_set() and self._interrupter is None:
                self._interrupter = threading.Thread(
                    target=self._interrupt, name="smt-interrupt", daemon=True
                )
                self._interrupter.start()

    def _interrupt(self) -> None:
        while True:
            with self._interrupter_lock:
                if not self._checking.is_set():
                    self._interrupter = None
                    return
            self._context.interrupt()
            time.sleep(INTERRUPT_PERIOD)

    def close(self) -> None:
        self._active.clear()
        self._forbid_templates.clear()

    def add_constraint(self, constraint: Constraint, scope: Scope = Scope.HORIZON) -> None:
        ground = resolve(self._names, constraint)
        self._constrained = True
        if ground is None:
            return  # it can never be violated
        entry = _Active(ground, scope)
        self._active.append(entry)
        if self._open:
            self._assert_in_scope(entry)

    def next_plan(self, time_budget: float | None = None) -> PlanResult:
        start = time.perf_counter()
        budget = self.options.time_budget if time_budget is None else time_budget
        deadline = None if budget is None else start + budget
        if self._last_plan is not None and not self._constrained:
            self.add_constraint(ForbidPlan(self._last_plan.operators), Scope.PERMANENT)
        while True:
            if self._cancelled.is_set():
                return self._result(PlanStatus.CANCELED, start, "canceled")
            if self._unsolvable:
                return self._result(
                    PlanStatus.UNSOLVABLE, start, "the goal is unreachable (relaxed reachability)"
                )
            if self._horizon > self.options.max_steps:
                return self._result(
                    PlanStatus.NO_PLAN_WITHIN_STEPS,
                    start,
                    f"no plan within {self.options.max_steps} steps",
                )
            if not self._open:
                self._open_scope()
            remaining = None if deadline is None else deadline - time.perf_counter()
            if remaining is not None and remaining <= 0:
                return self._result(PlanStatus.TIMED_OUT, start, f"timed out after {budget:g} s")
            answer = self._check(remaining)
            if self._cancelled.is_set():
                return self._result(PlanStatus.CANCELED, start, "canceled")
            if answer == z3.sat:
                plan = self._plan_from_model()
                if plan is not None:
                    self._last_plan = plan
                    self._constrained = False
                    self._plans += 1
                    return self._result(PlanStatus.FOUND, start, "", plan)
                continue
            if answer == z3.unknown:
                reason = self._solver.reason_unknown()
                return self._result(
                    PlanStatus.TIMED_OUT,
                    start,
                    f"timed out after {budget:g} s" if budget is not None else reason,
                )
            self._close_scope()
            self._horizon += 1

    # --- scopes and constraints ---------------------------------------------------------
    def _open_scope(self) -> None:
        with self._clock.stage("encode") as counts:
            while self._steps < self._horizon:
                t = self._steps
                self._solver.from_string(self._encoder.step(t))
                self._solver.from_string(self._invariant_text(t + 1))
                self._steps += 1
            for entry in self._active:
                if entry.scope is Scope.PERMANENT:
                    self._assert_at_base(entry)
            self._solver.push()
            self._solver.from_string(self._encoder.goal(self._horizon))
            for entry in self._active:
                self._assert_scoped_part(entry)
            counts.update(steps=self._steps)
        self._open = True

    def _close_scope(self) -> None:
        self._solver.pop()
        self._open = False
        self._active = [e for e in self._active if e.scope is Scope.PERMANENT]

    def _assert_at_base(self, entry: _Active) -> None:
        """Step clauses of a permanent constraint, for every existing step."""
        c = entry.constraint
        if isinstance(c, GroundForbidPlan) or (
            isinstance(c, GroundStateFormula) and c.when in (Occurrence.FINAL, Occurrence.SOMETIME)
        ):
            return  # these depend on the horizon: asserted in each goal scope
        for t in range(entry.based_until, self._steps):
            self._assert_step(c, t)
        entry.based_until = self._steps

    def _assert_scoped_part(self, entry: _Active) -> None:
        """What a constraint asserts inside the goal scope of the current horizon."""
        c = entry.constraint
        h = self._horizon
        first = entry.based_until if entry.scope is Scope.PERMANENT else 0
        if isinstance(c, GroundForbid):
            for t in range(first, h):
                self._assert_step(c, t)
        elif isinstance(c, GroundForbidPlan):
            self._assert_forbid_plan(c)
        elif c.when in (Occurrence.ALWAYS, Occurrence.NEVER):
            for t in range(first, h):
                self._assert_step(c, t)
            self._assert(state_text(self._encoder, c, state_view(str(h))))
        elif c.when is Occurrence.FINAL:
            self._assert(self._encoder.render.formula(c.formula, state_view(str(h))))
        else:
            parts = [
                self._encoder.render.formula(c.formula, state_view(str(t))) for t in range(h + 1)
            ]
            self._assert("(or " + " ".join(parts) + ")" if len(parts) > 1 else parts[0])

    def _assert_step(self, c: GroundConstraint, t: int) -> None:
        """The clauses of a step-wise constraint for step ``t``."""
        if isinstance(c, GroundForbid):
            template = self._forbid_templates.get(c)
            if template is None:
                template = self._forbid_templates[c] = forbid_template(self._encoder, c)
            self._assert(self._encoder.instantiate(template, t))
        elif isinstance(c, GroundStateFormula):
            parallel = self.options.encoding == "parallel"
            for text in state_step_texts(self._encoder, c, t, parallel):
                self._assert(text)

    def _assert_in_scope(self, entry: _Active) -> None:
        saved = entry.based_until
        entry.based_until = 0 if entry.scope is Scope.PERMANENT else saved
        self._assert_scoped_part(entry)
        entry.based_until = saved

    def _assert(self, formula: str) -> None:
        if formula != "true":
            self._solver.from_string(f"(assert {formula})")

    def _assert_forbid_plan(self, c: GroundForbidPlan) -> None:
        h = self._horizon
        if len(c.actions) > h:
            return
        if self.options.encoding == "sequential":
            self._assert(forbid_sequential_plan(self._encoder, c.actions, h))
            return
        self._fresh += 1
        self._solver.from_string(
            forbid_sequence_text(self._encoder, c.actions, h, f"fp{self._fresh}")
        )

    def _invariant_text(self, t: int) -> str:
        if self._invariant_template is None:
            self._invariant_template = invariant_template(self._encoder, self._invariants)
        return self._invariant_template.replace(TEMPLATE_STEP, str(t))

    # --- solving and reading plans ------------------------------------------------------
    def _check(self, remaining: float | None) -> z3.CheckSatResult:
        timeout = 0 if remaining is None else max(1, int(remaining * 1000))
        self._solver.set("timeout", timeout)
        with self._clock.stage("search") as counts:
            self._checking.set()
            try:
                if self._cancelled.is_set():
                    return z3.unknown
                answer = self._solver.check()
            finally:
                self._checking.clear()
            self._checks += 1
            counts.update(horizon=self._horizon, checks=self._checks)
        return answer

    def _readout(self, t: int) -> z3.BitVecRef:
        while len(self._readouts) <= t:
            step = len(self._readouts)
            width = max(1, len(self._task.actions))
            self._readouts.append(z3.BitVec(self._encoder.readout_name(step), width, self._context))
        return self._readouts[t]

    def _plan_from_model(self) -> Plan | None:
        model = self._solver.model()
        groups: list[list[int]] = []
        for t in range(self._horizon):
            if not self._task.actions:
                groups.append([])
                continue
            bits = model.eval(self._readout(t), model_completion=True).as_long()
            groups.append([j for j in self._encoder.order if (bits >> j) & 1])
        actions = [j for group in groups for j in group]
        states = simulate(self._task, actions)
        if not goal_holds(self._task, states[-1]):
            raise TaskError("internal error: the SMT model does not reach the goal")

        def acceptable(plan: Sequence[int], along: Sequence[GState]) -> bool:
            return not any(violated(self._task, e.constraint, plan, along) for e in self._active)

        if not acceptable(actions, states):
            self._assert(block_assignment(self._encoder, groups))
            return None
        # Drop detours, as long as the plan stays within the constraints (a detour that
        # makes the plan differ from a forbidden one stays).
        actions, states = eliminate_redundant(self._task, actions, acceptable, states)
        steps = _steps_of(groups, actions)
        return make_plan(self._task, actions, steps, self._horizon, "smt", states, self._spelling)

    def _result(
        self, status: PlanStatus, start: float, message: str, plan: Plan | None = None
    ) -> PlanResult:
        return PlanResult(
            status, plan, self.horizon, message, time.perf_counter() - start, self.statistics
        )


def _steps_of(groups: Sequence[Sequence[int]], actions: Sequence[int]) -> list[int]:
    """The horizon step of each action of a (possibly shortened) linearization."""
    steps: list[int] = []
    position = 0
    flat = [(t, j) for t, group in enumerate(groups) for j in group]
    for j in actions:
        while flat[position][1] != j:
            position += 1
        steps.append(flat[position][0])
        position += 1
    return steps
