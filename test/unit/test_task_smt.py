"""The incremental SMT planner: both encodings, optimal horizons, alternate plans under
constraints and their scopes, determinism, cancellation, budgets and limits."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from support.task_domains import ABOVE

from tmkit.task import generators
from tmkit.task.bfs import breadth_first_plan
from tmkit.task.constraints import (
    ForbidOperator,
    ForbidPlan,
    Occurrence,
    Scope,
    forbid_in_state,
    forbid_step,
    operator_from_expr,
    state_formula,
)
from tmkit.task.domain_parser import parse_domain, parse_domain_file
from tmkit.task.errors import ConstraintError, TaskError
from tmkit.task.facts import problem_from_facts
from tmkit.task.model import Problem
from tmkit.task.pipeline import load_problem
from tmkit.task.planner import PlannerOptions
from tmkit.task.plans import Operator, Plan, PlanResult, PlanStatus
from tmkit.task.problem_parser import parse_problem
from tmkit.task.smt_planner import SmtPlanner, SmtSession, solver_in
from tmkit.task.validator import validate

ROOT = Path(__file__).resolve().parents[2]
DOMAINS = ROOT / "config" / "domains"
SHIPPED = sorted(p for p in DOMAINS.glob("*/*.pddl") if p.name != "domain.pddl")
ENCODINGS = ("sequential", "parallel")

ABOVE_PROBLEM = """(define (problem tower) (:domain above) (:objects a b c d)
  (:init (ontable a) (ontable b) (on c b) (ontable d) (clear a) (clear c) (clear d) (handempty))
  (:goal (and (above a d) (above d b) (not (above c b)))))"""


def _shipped(path: Path) -> Problem:
    problem, _ = load_problem(path.parent / "domain.pddl", path)
    return problem


def _plan(
    problem: Problem, encoding: str = "parallel", **options: object
) -> tuple[SmtSession, PlanResult]:
    session = SmtPlanner().start(problem, PlannerOptions(encoding=encoding, **options))  # type: ignore[arg-type]
    return session, session.next_plan()


def _valid(problem: Problem, result: PlanResult) -> Plan:
    assert result.status is PlanStatus.FOUND and result.plan is not None, result.message
    report = validate(problem, result.plan)
    assert report.valid, report.message()
    return result.plan


def _generated(name: str, seed: int) -> Problem:
    domain = parse_domain_file(DOMAINS / name / "domain.pddl")
    text = (
        generators.blocksworld(3 + seed % 3, seed)
        if name == "blocksworld"
        else (generators.logistics(2, 1 + seed % 2, seed))
    )
    return parse_problem(text, f"{name}-{seed}.pddl", domain)


# --- plans ------------------------------------------------------------------------------


@pytest.mark.parametrize("encoding", ENCODINGS)
@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_problem_gets_a_valid_plan(path: Path, encoding: str) -> None:
    problem = _shipped(path)
    _, result = _plan(problem, encoding)
    plan = _valid(problem, result)
    assert plan.horizon == result.horizon and all(s.step < plan.horizon for s in plan.steps)
    assert result.statistics.seconds("search") > 0 and result.statistics.counts()["actions"] > 0


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(["blocksworld", "logistics"]), st.integers(0, 100_000))
def test_the_sequential_encoding_finds_the_optimal_length(name: str, seed: int) -> None:
    problem = _generated(name, seed)
    shortest = breadth_first_plan(problem)
    assert shortest is not None
    _, result = _plan(problem, "sequential")
    plan = _valid(problem, result)
    assert len(plan) == len(shortest) == result.horizon


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(["blocksworld", "logistics"]), st.integers(0, 100_000))
def test_parallel_plans_are_valid_and_never_longer_in_steps(name: str, seed: int) -> None:
    problem = _generated(name, seed)
    shortest = breadth_first_plan(problem)
    assert shortest is not None
    _, result = _plan(problem, "parallel")
    plan = _valid(problem, result)
    assert result.horizon <= len(shortest) <= len(plan)


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_recursive_derived_predicates_over_changing_facts(encoding: str) -> None:
    problem = parse_problem(ABOVE_PROBLEM, "tower.pddl", parse_domain(ABOVE, "above.pddl"))
    session, result = _plan(problem, encoding)
    plan = _valid(problem, result)
    assert session.task.derived_atoms and session.task.derived_order
    if encoding == "sequential":
        shortest = breadth_first_plan(problem)
        assert shortest is not None and len(plan) == len(shortest)


def test_a_problem_from_code_is_planned() -> None:
    domain = parse_domain_file(DOMAINS / "grid-blocksworld/domain.pddl")
    cells = [f"t__{i}__{j}" for i in range(2) for j in range(2)]
    problem = problem_from_facts(
        domain,
        [["BLOCK", "a", "b"], ["LOCATION", *cells]],
        [
            ["HANDEMPTY"],
            ["CLEAR", "a"],
            ["CLEAR", "b"],
            ["CLEAR", cells[2]],
            ["CLEAR", cells[3]],
            ["=", ["POSITION", "a"], cells[0]],
            ["=", ["POSITION", "b"], cells[1]],
        ],
        ["AND", ["=", ["POSITION", "a"], "b"]],
    )
    _, result = _plan(problem)
    plan = _valid(problem, result)
    assert [op.name for op in plan.operators] == ["PICK-UP", "STACK"]
    assert plan.steps[0].state.value(("POSITION", "a")) == cells[0]
    assert plan.final_state.value(("POSITION", "a")) == "b"


# --- alternates, constraints and scopes -------------------------------------------------------

TOWER = """(define (problem flip) (:domain blocksworld) (:objects a b - block)
  (:init (ontable a) (on b a) (clear b) (handempty)) (:goal (on a b)))"""


def _tower() -> Problem:
    return parse_problem(TOWER, "flip.pddl", parse_domain_file(DOMAINS / "blocksworld/domain.pddl"))


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_a_horizon_constraint_is_dropped_when_the_horizon_grows(encoding: str) -> None:
    problem = _tower()  # every plan starts with (unstack b a): nothing else applies
    session, result = _plan(problem, encoding, max_steps=8)
    first = _valid(problem, result)
    session.add_constraint(forbid_step(first, 0), Scope.HORIZON)
    again = session.next_plan()
    plan = _valid(problem, again)
    # the failed operator is tried again, in the same state, at a larger horizon
    assert again.horizon > result.horizon
    assert plan.operators[0] == first.operators[0] and plan.steps[0].state == first.steps[0].state


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_a_permanent_constraint_stays(encoding: str) -> None:
    problem = _tower()
    session, result = _plan(problem, encoding, max_steps=8)
    first = _valid(problem, result)
    session.add_constraint(forbid_step(first, 0), Scope.PERMANENT)
    again = session.next_plan()
    assert again.status is PlanStatus.NO_PLAN_WITHIN_STEPS and again.plan is None
    assert again.message == "no plan within 8 steps" and again.horizon == 8
    assert session.next_plan().status is PlanStatus.NO_PLAN_WITHIN_STEPS


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_forbidding_an_operator_in_a_state_gives_another_plan_at_the_same_horizon(
    encoding: str,
) -> None:
    problem, _ = load_problem(DOMAINS / "delivery/domain.pddl", DOMAINS / "delivery/small.pddl")
    session, result = _plan(problem, encoding)
    plans = [_valid(problem, result)]
    horizon = result.horizon
    same_horizon = 0
    for _ in range(4):
        last = plans[-1]
        k = len(last) // 2
        session.add_constraint(forbid_step(last, k), Scope.HORIZON)
        step = last.steps[k]
        result = session.next_plan()
        plan = _valid(problem, result)
        if result.horizon == horizon:  # the constraint holds (it is dropped when h grows)
            same_horizon += 1
            assert not any(
                s.operator == step.operator and s.state == step.state for s in plan.steps
            )
        horizon = result.horizon
        plans.append(plan)
    assert same_horizon >= 2
    assert len({p.operators for p in plans}) >= 3


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_the_collision_constraint_forbids_an_operator_in_a_partial_state(encoding: str) -> None:
    problem, _ = load_problem(
        DOMAINS / "grid-blocksworld/domain.pddl", DOMAINS / "grid-blocksworld/sussman.pddl"
    )
    session, result = _plan(problem, encoding)
    plan = _valid(problem, result)
    pick = next(s for s in plan.steps if s.operator.name == "PICK-UP")
    # as the semantics would say: "picking up block_b collides while block_c is on block_a"
    constraint = forbid_in_state(
        problem, pick.operator.expr(), [["=", ["POSITION", "block_c"], "block_a"]]
    )
    session.add_constraint(constraint, Scope.HORIZON)
    new = _valid(problem, session.next_plan())
    for step in new.steps:
        if step.operator == pick.operator:
            assert step.state.value(("POSITION", "block_c")) != "block_a"


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_forbidding_the_whole_plan_and_consecutive_plans_are_distinct(encoding: str) -> None:
    problem = _shipped(DOMAINS / "blocksworld/sussman.pddl")
    session, result = _plan(problem, encoding)
    first = _valid(problem, result)
    session.add_constraint(ForbidPlan(first.operators), Scope.PERMANENT)
    seen = {first.operators}
    for _ in range(4):  # the later ones without a new constraint: the last plan is forbidden
        plan = _valid(problem, session.next_plan())
        assert plan.operators not in seen
        seen.add(plan.operators)


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_caller_supplied_state_formulas(encoding: str) -> None:
    problem = _shipped(DOMAINS / "blocksworld/sussman.pddl")
    cases = [
        (
            "(not (holding b))",
            Occurrence.ALWAYS,
            lambda p: all(not s.state.holds(("holding", "b")) for s in p.steps),
        ),
        (
            "(holding b)",
            Occurrence.NEVER,
            lambda p: all(not s.state.holds(("holding", "b")) for s in p.steps),
        ),
        ("(ontable c)", Occurrence.FINAL, lambda p: p.final_state.holds(("ontable", "c"))),
        (
            "(on c b)",
            Occurrence.SOMETIME,
            lambda p: any(s.state.holds(("on", "c", "b")) for s in p.steps),
        ),
    ]
    for text, when, check in cases:
        session, _ = _plan(problem, encoding)
        session.add_constraint(state_formula(problem, text, when), Scope.PERMANENT)
        result = session.next_plan()
        if result.status is PlanStatus.FOUND:
            plan = _valid(problem, result)
            assert check(plan), (text, when)
        else:  # "never hold b" makes the Sussman goal unreachable (b must move onto c)
            assert when in (Occurrence.ALWAYS, Occurrence.NEVER)
            assert result.status is PlanStatus.NO_PLAN_WITHIN_STEPS


def test_constraints_with_unknown_names_are_rejected() -> None:
    problem = _shipped(DOMAINS / "blocksworld/sussman.pddl")
    session, _ = _plan(problem)
    with pytest.raises(ConstraintError):
        session.add_constraint(ForbidOperator(Operator("fly", ("a",))))
    with pytest.raises(ConstraintError):
        operator_from_expr(problem, ["pick-up", "a", "b"])
    with pytest.raises(ConstraintError):
        operator_from_expr(problem, ["pick-up", "zz"])
    with pytest.raises(TaskError):
        SmtPlanner().start(problem, PlannerOptions(encoding="quantum"))


# --- limits, budgets, cancellation, determinism ------------------------------------------------


def _hard() -> Problem:
    domain = parse_domain_file(DOMAINS / "blocksworld/domain.pddl")
    return parse_problem(generators.blocksworld(16, 7), "hard.pddl", domain)


def test_no_plan_within_the_maximum_horizon() -> None:
    problem = _shipped(DOMAINS / "blocksworld/sussman.pddl")
    _, result = _plan(problem, "sequential", max_steps=5)
    assert result.status is PlanStatus.NO_PLAN_WITHIN_STEPS and result.horizon == 5
    assert result.message == "no plan within 5 steps"


def test_an_unreachable_goal_is_unsolvable() -> None:
    problem = _shipped(DOMAINS / "blocksworld/sussman.pddl")
    text = "(define (problem p) (:domain blocksworld) (:objects a - block) (:init (clear a))"
    text += " (:goal (holding a)))"
    stuck = parse_problem(text, "p.pddl", problem.domain)
    _, result = _plan(stuck)
    assert result.status is PlanStatus.UNSOLVABLE and result.plan is None


def test_the_time_budget_gives_timed_out() -> None:
    session = SmtPlanner().start(_hard(), PlannerOptions(encoding="sequential"))
    result = session.next_plan(time_budget=0.3)
    assert result.status is PlanStatus.TIMED_OUT and result.plan is None
    assert result.seconds < 2.0 and "timed out" in result.message


def test_cancel_from_another_thread_stops_the_search() -> None:
    session = SmtPlanner().start(_hard(), PlannerOptions(encoding="sequential"))
    results: list[PlanResult] = []
    worker = threading.Thread(target=lambda: results.append(session.next_plan()))
    worker.start()
    time.sleep(0.5)
    assert worker.is_alive()
    canceled_at = time.perf_counter()
    session.cancel()
    worker.join(5.0)
    latency = time.perf_counter() - canceled_at
    assert not worker.is_alive() and results[0].status is PlanStatus.CANCELED
    # Promptly (the search stops, not the whole budget later); how promptly (≤ 0.1 s) is
    # bench/bench_task.py's figure: a loaded machine delays the thread, not the cancel.
    assert latency < 1.0, f"cancel took {latency * 1e3:.0f} ms"
    assert session.next_plan().status is PlanStatus.CANCELED


def test_repeated_cancels_start_one_interrupting_thread() -> None:
    # A check that z3 is slow to interrupt, held open: each cancel during it used to
    # start another thread re-sending the interrupt.
    session = SmtPlanner().start(_hard(), PlannerOptions(encoding="sequential"))
    session._checking.set()
    try:
        for _ in range(5):
            session.cancel()
        interrupters = sum(t.name == "smt-interrupt" for t in threading.enumerate())
    finally:
        session._checking.clear()
    assert interrupters == 1
    time.sleep(0.05)
    assert not any(t.name == "smt-interrupt" for t in threading.enumerate())


def _pigeonhole(n: int, context: z3.Context) -> list[z3.BoolRef]:
    """n pigeons in n - 1 holes: unsat, and hard for a SAT solver (n = 11: seconds)."""
    p = [[z3.Bool(f"p{i}_{j}", context) for j in range(n - 1)] for i in range(n)]
    clauses = [z3.Or(*row) for row in p]
    for j in range(n - 1):
        for i in range(n):
            clauses += [z3.Or(z3.Not(p[i][j]), z3.Not(p[k][j])) for k in range(i + 1, n)]
    return clauses


def test_a_sigint_during_a_check_reaches_the_process_not_z3() -> None:
    """z3 would take SIGINT during a check as its own interrupt (the check ends as
    'unknown' and the process never learns of the Ctrl-C): ``tmkit plan`` hung so."""
    seen: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda number, frame: seen.append(number))
    try:
        context = z3.Context()
        solver = solver_in(context, 0)
        solver.add(*_pigeonhole(11, context))
        answers: list[z3.CheckSatResult] = []
        worker = threading.Thread(target=lambda: answers.append(solver.check()))
        worker.start()
        time.sleep(0.3)  # inside the check
        os.kill(os.getpid(), signal.SIGINT)
        deadline = time.monotonic() + 2.0
        while not seen and time.monotonic() < deadline:
            time.sleep(0.01)  # the handler runs in this (the main) thread
        assert seen == [signal.SIGINT] and worker.is_alive()  # and the check goes on
        while worker.is_alive():
            context.interrupt()
            worker.join(0.01)
        assert answers == [z3.unknown]
    finally:
        signal.signal(signal.SIGINT, previous)


DETERMINISM = """
import sys
from tmkit.task.pipeline import load_problem
from tmkit.task.planner import PlannerOptions
from tmkit.task.planner import PlannerOptions
from tmkit.task.smt_planner import SmtPlanner
from tmkit.task.constraints import forbid_step
from tmkit.task.validator import validate
problem, _ = load_problem(sys.argv[1], sys.argv[2])
session = SmtPlanner().start(problem, PlannerOptions(encoding=sys.argv[3]))
plan = session.next_plan().plan
session.add_constraint(forbid_step(plan, 1))
second = session.next_plan().plan
if not (validate(problem, plan).valid and validate(problem, second).valid):
    sys.exit("invalid plan")
print(plan.plan_lines(), second.plan_lines())
"""


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_the_same_inputs_give_the_same_plans(encoding: str) -> None:
    args = [
        str(DOMAINS / "grid-blocksworld/domain.pddl"),
        str(DOMAINS / "grid-blocksworld/sussman.pddl"),
        encoding,
    ]
    outputs = set()
    for seed in ("1", "2", "3"):
        done = subprocess.run(
            [sys.executable, "-c", DETERMINISM, *args],
            capture_output=True,
            text=True,
            check=True,
            env={**__import__("os").environ, "PYTHONHASHSEED": seed},
        )
        outputs.add(done.stdout)
    assert len(outputs) == 1
