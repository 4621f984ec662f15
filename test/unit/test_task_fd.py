"""The Fast Downward planner behind the same interface: the binary from the wheel, the
compilation of object fluents, types and constraints into PDDL, horizons, cancellation."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from tmkit.task import generators
from tmkit.task.bfs import breadth_first_plan
from tmkit.task.constraints import (
    ForbidOperator,
    ForbidPlan,
    Occurrence,
    Scope,
    forbid_in_state,
    forbid_step,
    state_formula,
)
from tmkit.task.domain_parser import parse_domain, parse_domain_file
from tmkit.task.errors import PlannerError
from tmkit.task.fd_compile import compile_task
from tmkit.task.fd_planner import FastDownwardPlanner, FastDownwardSession, fast_downward_driver
from tmkit.task.model import Problem
from tmkit.task.pipeline import load_problem
from tmkit.task.planner import PlannerOptions, planner_named
from tmkit.task.plans import Plan, PlanResult, PlanStatus
from tmkit.task.problem_parser import parse_problem
from tmkit.task.validator import validate

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"
SHIPPED = sorted(p for p in DOMAINS.glob("*/*.pddl") if p.name != "domain.pddl")
TOWER = """(define (problem flip) (:domain blocksworld) (:objects a b - block)
  (:init (ontable a) (on b a) (clear b) (handempty)) (:goal (on a b)))"""


def _shipped(path: Path) -> Problem:
    problem, _ = load_problem(path.parent / "domain.pddl", path)
    return problem


def _session(problem: Problem, **options: object) -> FastDownwardSession:
    return FastDownwardPlanner().start(problem, PlannerOptions(**options))  # type: ignore[arg-type]


def _valid(problem: Problem, result: PlanResult) -> Plan:
    assert result.status is PlanStatus.FOUND and result.plan is not None, result.message
    report = validate(problem, result.plan)
    assert report.valid, report.message()
    return result.plan


def test_the_binary_comes_from_the_wheel() -> None:
    driver = fast_downward_driver()
    assert driver.name == "fast-downward.py" and "up_fast_downward" in str(driver)
    assert (driver.parent / "builds" / "release" / "bin" / "downward").is_file()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_problem_gets_a_valid_plan(path: Path) -> None:
    problem = _shipped(path)
    session = planner_named("fast-downward").start(problem, PlannerOptions())
    result = session.next_plan()
    plan = _valid(problem, result)
    assert plan.planner == "fast-downward" and result.horizon == len(plan)
    assert result.statistics.counts()["runs"] == 1


@pytest.mark.parametrize("name", ["blocksworld", "grid-blocksworld", "logistics"])
def test_the_compiled_task_has_the_same_shortest_plans(name: str) -> None:
    domain = parse_domain_file(DOMAINS / name / "domain.pddl")
    text = {
        "blocksworld": generators.blocksworld(4, 2),
        "grid-blocksworld": generators.grid_blocksworld(2, 1, size=2),
        "logistics": generators.logistics(2, 1, 5),
    }[name]
    problem = parse_problem(text, "p.pddl", domain)
    compiled = compile_task(problem, [])
    again = parse_problem(
        compiled.problem, "compiled-p.pddl", parse_domain(compiled.domain, "compiled.pddl")
    )
    original, translated = breadth_first_plan(problem), breadth_first_plan(again)
    assert original is not None and translated is not None
    assert len(original) == len(translated)


def test_a_forbidden_operator_is_avoided_at_the_same_horizon() -> None:
    problem = _shipped(DOMAINS / "delivery/small.pddl")
    session = _session(problem)
    first = _valid(problem, session.next_plan())
    session.add_constraint(forbid_step(first, 2), Scope.HORIZON)
    result = session.next_plan()
    second = _valid(problem, result)
    if result.horizon == len(first):
        step = first.steps[2]
        assert not any(s.operator == step.operator and s.state == step.state for s in second.steps)
    assert result.statistics.counts()["runs"] >= 2


def test_horizon_constraints_are_dropped_and_permanent_ones_kept() -> None:
    domain = parse_domain_file(DOMAINS / "blocksworld/domain.pddl")
    problem = parse_problem(TOWER, "flip.pddl", domain)
    session = _session(problem, max_steps=6)
    first = _valid(problem, session.next_plan())
    session.add_constraint(forbid_step(first, 0), Scope.HORIZON)
    again = session.next_plan()
    plan = _valid(problem, again)
    assert again.horizon > len(first) and plan.operators[0] == first.operators[0]
    session.add_constraint(forbid_step(first, 0), Scope.PERMANENT)
    final = session.next_plan()
    assert final.status is PlanStatus.NO_PLAN_WITHIN_STEPS and final.plan is None


def test_collision_constraints_plans_and_formulas_are_compiled() -> None:
    problem = _shipped(DOMAINS / "grid-blocksworld/sussman.pddl")
    session = _session(problem)
    first = _valid(problem, session.next_plan())
    pick = next(s for s in first.steps if s.operator.name == "PICK-UP")
    session.add_constraint(
        forbid_in_state(problem, pick.operator.expr(), [["=", ["POSITION", "block_c"], "block_a"]])
    )
    session.add_constraint(ForbidPlan(first.operators), Scope.PERMANENT)
    session.add_constraint(state_formula(problem, "(not (holding block_b))", Occurrence.SOMETIME))
    plan = _valid(problem, session.next_plan())
    assert plan.operators != first.operators
    assert any(not s.state.holds(("HOLDING", "block_b")) for s in plan.steps)
    for step in plan.steps:
        if step.operator == pick.operator:
            assert step.state.value(("POSITION", "block_c")) != "block_a"


def test_an_optimal_configuration_finds_optimal_plans_and_alternates() -> None:
    problem = _shipped(DOMAINS / "blocksworld/sussman.pddl")
    session = _session(problem, search="astar(lmcut())")
    first = _valid(problem, session.next_plan())
    assert len(first) == 6
    session.add_constraint(ForbidOperator(first.operators[2]), Scope.HORIZON)  # anywhere
    second = _valid(problem, session.next_plan())
    assert first.operators[2] not in second.operators or second.horizon > 6


def test_an_unsupported_search_is_a_clear_error() -> None:
    problem = _shipped(DOMAINS / "delivery/small.pddl")  # derived predicates: no lmcut
    session = _session(problem, search="astar(lmcut())")
    with pytest.raises(PlannerError) as info:
        session.next_plan()
    assert "does not support" in str(info.value)


def _hard() -> Problem:
    domain = parse_domain_file(DOMAINS / "blocksworld/domain.pddl")
    return parse_problem(generators.blocksworld(14, 3), "hard.pddl", domain)


def test_cancel_kills_the_search() -> None:
    session = _session(_hard(), search="astar(blind())")
    results: list[PlanResult] = []
    worker = threading.Thread(target=lambda: results.append(session.next_plan()))
    worker.start()
    time.sleep(1.0)
    assert worker.is_alive()
    started = time.perf_counter()
    session.cancel()
    worker.join(5.0)
    latency = time.perf_counter() - started
    assert not worker.is_alive() and results[0].status is PlanStatus.CANCELED
    # Promptly (the search stops, not the whole budget later); how promptly (≤ 0.1 s) is
    # bench/bench_task.py's figure: a loaded machine delays the thread, not the cancel.
    assert latency < 1.0, f"cancel took {latency * 1e3:.0f} ms"


def test_the_time_budget_gives_timed_out() -> None:
    session = _session(_hard(), search="astar(blind())")
    result = session.next_plan(time_budget=1.0)
    assert result.status is PlanStatus.TIMED_OUT and result.seconds < 4.0
