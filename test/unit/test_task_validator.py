"""The validator reports valid plans, the first inapplicable step with its unmet
preconditions, unmet goals and conflicting effects; the breadth-first reference planner
finds shortest plans."""

from __future__ import annotations

from pathlib import Path

from tmkit.task.bfs import breadth_first_plan
from tmkit.task.domain_parser import parse_domain
from tmkit.task.model import Problem
from tmkit.task.pipeline import load_problem
from tmkit.task.plans import Operator
from tmkit.task.problem_parser import parse_problem
from tmkit.task.validator import validate

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"
SUSSMAN = [
    Operator("unstack", ("c", "a")),
    Operator("put-down", ("c",)),
    Operator("pick-up", ("b",)),
    Operator("stack", ("b", "c")),
    Operator("pick-up", ("a",)),
    Operator("stack", ("a", "b")),
]


def _sussman() -> Problem:
    problem, _ = load_problem(
        DOMAINS / "blocksworld/domain.pddl", DOMAINS / "blocksworld/sussman.pddl"
    )
    return problem


def test_a_correct_plan_is_valid() -> None:
    report = validate(_sussman(), SUSSMAN)
    assert report.valid and report.steps == 6 and report.message() == "valid plan of 6 steps"


def test_the_first_inapplicable_step_and_its_unmet_preconditions() -> None:
    plan = [SUSSMAN[0], SUSSMAN[2], *SUSSMAN[1:]]  # pick up b while holding c
    report = validate(_sussman(), plan)
    assert not report.valid and report.failed_step == 1
    assert report.failed_operator == Operator("pick-up", ("b",))
    assert report.unmet == ("(handempty)",)
    assert "step 1 (pick-up b) is not applicable: (handempty)" in report.message()


def test_unmet_goals_are_listed() -> None:
    report = validate(_sussman(), SUSSMAN[:4])
    assert not report.valid and report.failed_step is None
    assert report.unmet_goals == ("(on a b)",)


def test_unknown_actions_and_bad_arguments_are_reported() -> None:
    assert "unknown action" in validate(_sussman(), [Operator("fly", ("a",))]).message()
    assert "wrong arguments" in validate(_sussman(), [Operator("pick-up", ("z",))]).message()
    assert "wrong arguments" in validate(_sussman(), [Operator("pick-up", ("a", "b"))]).message()


def test_conflicting_assignments_make_a_step_inapplicable() -> None:
    domain = parse_domain(
        """(define (domain c) (:requirements :typing :object-fluents :conditional-effects)
        (:types t) (:functions (f ?x - t) - t)
        (:action set :parameters (?x ?y ?z - t) :precondition (and)
          :effect (and (assign (f ?x) ?y) (assign (f ?x) ?z))))""",
        "c.pddl",
    )
    problem = parse_problem(
        "(define (problem p) (:domain c) (:objects a b - t) (:init) (:goal (= (f a) b)))",
        "p.pddl",
        domain,
    )
    assert validate(problem, [Operator("set", ("a", "b", "b"))]).valid
    report = validate(problem, [Operator("set", ("a", "a", "b"))])
    assert not report.valid and "conflicting assignments to (f a)" in report.reason


def test_names_match_without_regard_to_case() -> None:
    shouted = [Operator(op.name.upper(), tuple(a.upper() for a in op.args)) for op in SUSSMAN]
    assert validate(_sussman(), shouted).valid


def test_breadth_first_search_finds_a_shortest_plan() -> None:
    problem = _sussman()
    plan = breadth_first_plan(problem)
    assert plan is not None and len(plan) == 6 and validate(problem, plan).valid
    hanoi, _ = load_problem(DOMAINS / "hanoi/domain.pddl", DOMAINS / "hanoi/hanoi-3.pddl")
    moves = breadth_first_plan(hanoi)
    assert moves is not None and len(moves) == 7 and validate(hanoi, moves).valid


def test_breadth_first_search_reports_unreachable_goals() -> None:
    problem = _sussman()
    text = "(define (problem p) (:domain blocksworld) (:objects a b - block)"
    text += " (:init (ontable a) (ontable b) (clear a) (clear b) (handempty)) (:goal (on a a)))"
    assert breadth_first_plan(parse_problem(text, "p.pddl", problem.domain)) is None
