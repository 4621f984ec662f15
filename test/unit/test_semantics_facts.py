"""The task problem of a scene: objects of the start and goal scenes, the start's facts,
the goal scene's goal, plus fact files and goal facts; wrong facts are reported as the
semantics function's."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from test_tmp_fixtures import SEMANTICS, domain, make_semantics, scara_scene

from tmkit.semantics import SemanticsError, task_problem
from tmkit.task import TaskError, validate
from tmkit.task.model import And, Eq, FTerm, Obj
from tmkit.task.plans import Operator
from tmkit.task.problem_parser import parse_problem

START = {"a": (-1, -1), "c": "a", "b": (0, 0)}
GOAL = {"c": (1, 2), "b": "c", "a": "b"}


def sussman_like():
    start, goal = scara_scene(START), scara_scene(GOAL)
    return task_problem(domain(), SEMANTICS, start, start.variables.default(), goal_scene=goal)


def test_the_start_scene_gives_the_initial_state() -> None:
    problem = sussman_like()
    assert problem.init_values[("position", "a")] == "table__-1__-1"
    assert problem.init_values[("position", "c")] == "a"
    assert ("clear", "c") in problem.init_atoms and ("clear", "a") not in problem.init_atoms
    assert ("handempty",) in problem.init_atoms
    assert ("clear", "table__1__2") in problem.init_atoms
    assert problem.objects["a"] == ("block",) and problem.objects["table__2__3"] == ("location",)


def test_the_goal_scene_gives_the_goal() -> None:
    goal = sussman_like().goal
    assert isinstance(goal, And)
    wanted = {("c", "table__1__2"), ("b", "c"), ("a", "b")}
    got = {(p.left.args[0].name, p.right.name) for p in goal.args if isinstance(p, Eq)}  # type: ignore[union-attr]
    assert got == wanted
    plan = [
        Operator("UNSTACK", ("c", "a")),
        Operator("PUT-DOWN", ("c", "table__1__2")),
        Operator("PICK-UP", ("b", "table__0__0")),
        Operator("STACK", ("b", "c")),
        Operator("PICK-UP", ("a", "table__-1__-1")),
        Operator("STACK", ("a", "b")),
    ]
    assert validate(sussman_like(), plan).valid


def test_fact_files_and_goal_facts_are_added(tmp_path: Path) -> None:
    facts = tmp_path / "extra.pddl"
    facts.write_text(
        textwrap.dedent("""
        (define (problem extra) (:domain grid-blocksworld)
          (:objects spare - LOCATION)
          (:init (CLEAR spare))
          (:goal (CLEAR spare)))
        """)
    )
    parsed = parse_problem(facts.read_text(), str(facts), domain())
    start = scara_scene(START)
    problem = task_problem(
        domain(),
        SEMANTICS,
        start,
        start.variables.default(),
        fact_problems=[parsed],
        goal_facts=["(= (POSITION a) b)"],
    )
    assert problem.objects["spare"] == ("location",)
    assert ("clear", "spare") in problem.init_atoms
    text = str(problem.goal)
    assert "spare" in text and "position" in text
    eq = Eq(FTerm("position", (Obj("a"),)), Obj("b"))
    assert eq in problem.goal.args  # type: ignore[union-attr]


def test_a_task_needs_a_goal() -> None:
    start = scara_scene(START)
    with pytest.raises(SemanticsError, match="has no goal"):
        task_problem(domain(), SEMANTICS, start, start.variables.default())


def test_bad_facts_are_the_semantics_functions() -> None:
    semantics = make_semantics()
    semantics.scene_state(lambda scene, config: [["HOLDNIG", "a"]])
    frozen = semantics.freeze("made-up.py")
    start = scara_scene(START)
    with pytest.raises(SemanticsError) as caught:
        task_problem(domain(), frozen, start, start.variables.default(), goal_facts=["(HANDEMPTY)"])
    assert "scene_state" in caught.value.message and "HOLDNIG" in caught.value.message
    semantics.scene_state(lambda scene, config: [["HANDEMPTY"]])
    semantics.goal_state(lambda scene, config: [["CLEAR", "nothing_like_it"]])
    frozen = semantics.freeze("made-up.py")
    with pytest.raises(SemanticsError, match="goal_state gave invalid goal facts"):
        task_problem(domain(), frozen, start, start.variables.default(), goal_scene=start)
    with pytest.raises(TaskError, match=r"goal_facts\[0\]"):
        task_problem(domain(), SEMANTICS, start, start.variables.default(), goal_facts=["(on a"])


def test_objects_may_come_in_nested_lists() -> None:
    semantics = make_semantics()
    semantics.scene_objects(
        lambda scene: [["BLOCK", ["a", "b"], "c"], ["LOCATION", ["table__0__0"]]]
    )
    semantics.scene_state(lambda scene, config: [["HANDEMPTY"]])
    start = scara_scene(START)
    problem = task_problem(
        domain(),
        semantics.freeze("nested.py"),
        start,
        start.variables.default(),
        goal_facts=["(HANDEMPTY)"],
    )
    assert set(problem.objects) == {"a", "b", "c", "table__0__0"}
