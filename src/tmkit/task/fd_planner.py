"""The Fast Downward task planner behind :class:`TaskPlanner`: forward search on a
compiled PDDL task.

Each request writes the problem with every constraint in force compiled into it
(:mod:`tmkit.task.fd_compile`) to a temporary directory and runs the Fast Downward
binary that ships in the ``up-fast-downward`` wheel (its ``fast-downward.py`` driver)
as a child process, with the configured search (``lama-first`` by default, or a
``--search`` string such as ``astar(lmcut())``).

The horizon follows the SMT planner's semantics: the first request searches without a
bound and sets the horizon to the length of the plan found (or ``max_steps`` if it is
longer, searching again within that bound); later requests search for plans of at most
``horizon`` actions with every constraint; when there is none, the horizon grows by one
and ``HORIZON``-scoped constraints are dropped. Proving that no plan fits a horizon is an
exhaustive search for Fast Downward, so the time budget matters more here.

Cancellation kills the child's process group. Plans are mapped back to ground actions,
simulated on the ground task and checked against the constraints, like the SMT
planner's.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from tmkit.task.constraints import Constraint, ForbidPlan, Scope
from tmkit.task.errors import PlannerError, TaskError
from tmkit.task.fd_compile import compile_task
from tmkit.task.fd_fluents import undefined_before_assignments
from tmkit.task.ground_constraints import (
    GroundConstraint,
    TaskNames,
    make_plan,
    resolve,
    simulate,
    violated,
)
from tmkit.task.ground_model import GConst, GroundTask, goal_holds
from tmkit.task.invariants import binary_invariants
from tmkit.task.model import Problem
from tmkit.task.pipeline import StageClock, Statistics, ground_problem
from tmkit.task.planner import PlannerOptions
from tmkit.task.plans import Plan, PlanResult, PlanStatus

#: Fast Downward exit codes (driver/returncodes.py of Fast Downward).
SUCCESS = 0
UNSOLVABLE = (10, 11)
UNSOLVED_INCOMPLETE = 12
OUT_OF_TIME = (21, 23, 24)
UNSUPPORTED = 34
POLL_PERIOD = 0.01  # s, how often a running search checks for cancellation


def fast_downward_driver() -> Path:
    """The ``fast-downward.py`` driver inside the installed ``up-fast-downward`` wheel."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlannerError("Fast Downward is not installed (the 'up-fast-downward' package)")
    for location in spec.submodule_search_locations:
        driver = Path(location) / "downward" / "fast-downward.py"
        if driver.is_file():
            return driver
    raise PlannerError("the 'up-fast-downward' package has no downward/fast-downward.py driver")


@dataclass(frozen=True)
class SearchRun:
    """One run of the binary: exit code, plan lines, wall time (s) and its log counts."""

    exit_code: int
    plan: tuple[tuple[str, ...], ...]
    seconds: float
    counts: dict[str, int]
    log: str


def search_arguments(search: str) -> list[str]:
    """``--alias NAME`` for an alias (a word), else ``--search CONFIG``."""
    if re.fullmatch(r"[A-Za-z0-9_-]+", search):
        return ["--alias", search]
    return ["--search", search]


class FastDownwardPlanner:
    name = "fast-downward"

    def start(self, problem: Problem, options: PlannerOptions) -> FastDownwardSession:
        return FastDownwardSession(problem, options)


class FastDownwardSession:
    def __init__(
        self, problem: Problem, options: PlannerOptions, task: GroundTask | None = None
    ) -> None:
        if options.max_steps < 0:
            raise TaskError(f"max_steps must be at least 0, got {options.max_steps}")
        self.options = options
        self.problem = problem
        self._driver = fast_downward_driver()
        self._clock = StageClock()
        if task is None:
            task, stats = ground_problem(problem)
            self._clock.add(stats.stages)
        self._task = task
        self._names = TaskNames(task)
        with self._clock.stage("encode") as counts:
            invariants = binary_invariants(task)
            self._undefined_before = undefined_before_assignments(task, invariants)
            counts.update(invariants=len(invariants.clauses))
        self._horizon: int | None = None
        self._active: list[tuple[Constraint, GroundConstraint | None, Scope]] = []
        self._last_plan: Plan | None = None
        self._constrained = False
        self._cancelled = threading.Event()
        self._process: subprocess.Popen[bytes] | None = None
        self._lock = threading.Lock()
        self._runs = 0

    @property
    def task(self) -> GroundTask:
        return self._task

    @property
    def horizon(self) -> int:
        return self.options.max_steps if self._horizon is None else self._horizon

    @property
    def statistics(self) -> Statistics:
        return self._clock.statistics()

    def add_constraint(self, constraint: Constraint, scope: Scope = Scope.HORIZON) -> None:
        ground = resolve(self._names, constraint)
        self._constrained = True
        if ground is not None:
            self._active.append((constraint, ground, scope))

    def cancel(self) -> None:
        self._cancelled.set()
        with self._lock:
            process = self._process
        if process is not None and process.poll() is None:
            _kill(process)

    def close(self) -> None:
        self.cancel()

    def next_plan(self, time_budget: float | None = None) -> PlanResult:
        start = time.perf_counter()
        budget = self.options.time_budget if time_budget is None else time_budget
        deadline = None if budget is None else start + budget
        if self._last_plan is not None and not self._constrained:
            self.add_constraint(ForbidPlan(self._last_plan.operators), Scope.PERMANENT)
        if self._task.goal == GConst(False):
            return self._result(
                PlanStatus.UNSOLVABLE, start, "the goal is unreachable (relaxed reachability)"
            )
        while True:
            if self._cancelled.is_set():
                return self._result(PlanStatus.CANCELED, start, "canceled")
            if self._horizon is not None and self._horizon > self.options.max_steps:
                return self._result(
                    PlanStatus.NO_PLAN_WITHIN_STEPS,
                    start,
                    f"no plan within {self.options.max_steps} steps",
                )
            remaining = None if deadline is None else deadline - time.perf_counter()
            if remaining is not None and remaining <= 0:
                return self._result(PlanStatus.TIMED_OUT, start, f"timed out after {budget:g} s")
            bound = self._horizon
            run = self._search(bound, remaining)
            if self._cancelled.is_set():
                return self._result(PlanStatus.CANCELED, start, "canceled")
            if run.exit_code == SUCCESS:
                plan = self._plan(run, bound)
                if plan is None:
                    continue
                if self._horizon is None:
                    if len(plan) > self.options.max_steps:
                        self._horizon = self.options.max_steps
                        continue
                    self._horizon = len(plan)
                self._last_plan = plan
                self._constrained = False
                return self._result(PlanStatus.FOUND, start, "", plan)
            if run.exit_code in UNSOLVABLE or run.exit_code == UNSOLVED_INCOMPLETE:
                if bound is None:
                    return self._result(
                        PlanStatus.UNSOLVABLE, start, "Fast Downward proved the task unsolvable"
                    )
                self._horizon = bound + 1
                self._active = [a for a in self._active if a[2] is Scope.PERMANENT]
                continue
            out_of_time = deadline is not None and time.perf_counter() >= deadline - 0.05
            if run.exit_code in OUT_OF_TIME or run.exit_code < 0 or out_of_time:
                return self._result(PlanStatus.TIMED_OUT, start, f"timed out after {budget:g} s")
            tail = "\n".join(run.log.strip().splitlines()[-8:])
            if run.exit_code == UNSUPPORTED:
                raise PlannerError(
                    f"Fast Downward does not support this task with search "
                    f"'{self.options.search}' (exit {run.exit_code}):\n{tail}"
                )
            raise PlannerError(f"Fast Downward failed (exit {run.exit_code}):\n{tail}")

    # --- one run of the binary ----------------------------------------------------------
    def _search(self, bound: int | None, remaining: float | None) -> SearchRun:
        clock = self._clock
        with clock.stage("encode") as counts:
            compiled = compile_task(
                self.problem, [a[0] for a in self._active], bound, self._undefined_before
            )
            counts.update(constraints=len(self._active), bound=-1 if bound is None else bound)
        with tempfile.TemporaryDirectory(prefix="tmkit-fd-") as work:
            folder = Path(work)
            (folder / "domain.pddl").write_text(compiled.domain, encoding="utf-8")
            (folder / "problem.pddl").write_text(compiled.problem, encoding="utf-8")
            command = [
                sys.executable,
                str(self._driver),
                "--plan-file",
                str(folder / "plan"),
                "--sas-file",
                str(folder / "output.sas"),
            ]
            search = search_arguments(self.options.search)
            if search[0] == "--alias":  # driver options come before the input files
                command += search
            command += [str(folder / "domain.pddl"), str(folder / "problem.pddl")]
            if search[0] == "--search":
                command += search
            with clock.stage("search") as counts:
                started = time.perf_counter()
                log = self._run(command, folder, remaining)
                seconds = time.perf_counter() - started
                exit_code = self._exit_code
                self._runs += 1
                run_counts = _log_counts(log)
                counts.update(runs=self._runs, **run_counts)
            plan_lines: list[tuple[str, ...]] = []
            plan_file = folder / "plan"
            if exit_code == SUCCESS and plan_file.is_file():
                for raw in plan_file.read_text(encoding="utf-8").splitlines():
                    line = raw.strip()
                    if line.startswith("(") and line.endswith(")"):
                        name, *args = line[1:-1].split()
                        plan_lines.append(compiled.operator(name, args))
        return SearchRun(exit_code, tuple(plan_lines), seconds, run_counts, log)

    def _run(self, command: list[str], folder: Path, remaining: float | None) -> str:
        log_path = folder / "log"
        with log_path.open("wb") as log:
            process = subprocess.Popen(
                command, stdout=log, stderr=subprocess.STDOUT, cwd=folder, start_new_session=True
            )
            with self._lock:
                self._process = process
            # the budget is enforced here (Fast Downward's own limits are CPU limits split
            # between its components); the child's whole process group is killed
            deadline = None if remaining is None else time.monotonic() + remaining
            try:
                while process.poll() is None:
                    if self._cancelled.is_set() or (
                        deadline is not None and time.monotonic() > deadline
                    ):
                        _kill(process)
                        break
                    try:
                        process.wait(POLL_PERIOD)
                    except subprocess.TimeoutExpired:
                        continue
                process.wait()
            finally:
                with self._lock:
                    self._process = None
        self._exit_code = process.returncode if process.returncode is not None else -1
        return log_path.read_text(encoding="utf-8", errors="replace")

    def _plan(self, run: SearchRun, bound: int | None) -> Plan | None:
        index = self._task.action_index()
        actions: list[int] = []
        for line in run.plan:
            found = index.get((line[0], tuple(line[1:])))
            if found is None:
                raise PlannerError(f"Fast Downward planned an unknown action: ({' '.join(line)})")
            actions.append(found)
        states = simulate(self._task, actions)
        if not goal_holds(self._task, states[-1]):
            raise PlannerError("Fast Downward's plan does not reach the goal on the ground task")
        if any(
            violated(self._task, g, actions, states) for _, g, _ in self._active if g is not None
        ):
            raise PlannerError("Fast Downward's plan violates a constraint it was compiled with")
        horizon = len(actions) if bound is None else bound
        return make_plan(
            self._task, actions, list(range(len(actions))), horizon, "fast-downward", states
        )

    def _result(
        self, status: PlanStatus, start: float, message: str, plan: Plan | None = None
    ) -> PlanResult:
        return PlanResult(
            status, plan, self.horizon, message, time.perf_counter() - start, self.statistics
        )


def _kill(process: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signal.SIGKILL)


def _log_counts(log: str) -> dict[str, int]:
    counts: dict[str, int] = {}
    for key, pattern in (
        ("expanded", r"Expanded (\d+) state"),
        ("evaluated", r"Evaluated (\d+) state"),
        ("peak_memory_kb", r"Peak memory: (\d+) KB"),
        ("fd_actions", r"Translator operators: (\d+)"),
        ("fd_variables", r"Translator variables: (\d+)"),
    ):
        found = re.findall(pattern, log)
        if found:
            counts[key] = int(found[-1])
    return counts


__all__ = ["FastDownwardPlanner", "FastDownwardSession", "fast_downward_driver"]
