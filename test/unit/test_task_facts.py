"""Problems from code: nested prefix lists as the domain semantics produce them."""

from __future__ import annotations

from pathlib import Path

import pytest

from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.errors import FactError, PddlError
from tmkit.task.facts import goal_from_text, problem_from_facts
from tmkit.task.model import And, Atom, Eq, FTerm, Obj
from tmkit.task.problem_parser import parse_problem_file

GRID = Path(__file__).resolve().parents[2] / "config" / "domains" / "grid-blocksworld"
CELLS = [f"front_table__{i}__{j}" for i in range(-3, 4) for j in range(-3, 4)]


def _sussman_lists() -> tuple[list[list[str]], list[object], list[object]]:
    objects: list[list[str]] = [["BLOCK", "block_a", "block_b", "block_c"], ["LOCATION", *CELLS]]
    occupied = {"front_table__0__1", "front_table__1__-1"}
    init: list[object] = [
        ["HANDEMPTY"],
        ["CLEAR", "block_b"],
        ["CLEAR", "block_c"],
        ["=", ["POSITION", "block_a"], "front_table__0__1"],
        ["=", ["POSITION", "block_b"], "front_table__1__-1"],
        ["=", ["POSITION", "block_c"], "block_a"],
        ["NOT", ["HOLDING", "block_a"]],
    ]
    init += [["CLEAR", c] for c in CELLS if c not in occupied]
    goal: list[object] = [
        "AND",
        ["=", ["POSITION", "block_a"], "block_b"],
        ["=", ["POSITION", "block_b"], "block_c"],
    ]
    return objects, init, goal


def test_facts_from_code_give_the_same_problem_as_the_file() -> None:
    domain = parse_domain_file(GRID / "domain.pddl")
    from_file = parse_problem_file(GRID / "sussman.pddl", domain)
    objects, init, goal = _sussman_lists()
    from_code = problem_from_facts(domain, objects, init, goal, name="baxter-sussman")
    assert from_code.objects == from_file.objects
    assert from_code.init_atoms == from_file.init_atoms
    assert from_code.init_values == from_file.init_values
    assert from_code.goal == from_file.goal
    assert from_code.spell("block_a") == "block_a"


def test_goal_may_be_a_list_of_facts() -> None:
    domain = parse_domain_file(GRID / "domain.pddl")
    objects, init, _ = _sussman_lists()
    problem = problem_from_facts(domain, objects, init, [["HOLDING", "block_c"], ["HANDEMPTY"]])
    assert problem.goal == And((Atom("holding", (Obj("block_c"),)), Atom("handempty", ())))


@pytest.mark.parametrize(
    ("where", "bad", "message"),
    [
        (
            "init",
            ["ONTABLE", "block_a"],
            "['ONTABLE', 'block_a'] (at init[N][0]): undeclared predicate 'ONTABLE'",
        ),
        (
            "init",
            ["CLEAR"],
            "['CLEAR']: wrong number of arguments: predicate 'clear' takes 1, got 0",
        ),
        (
            "init",
            ["CLEAR", "block_z"],
            "['CLEAR', 'block_z'] (at init[N][1]): undeclared object 'block_z'",
        ),
        ("init", ["=", ["POSITION", "block_a"], 3], "(at init[N][2]): 3 is a int"),
        (
            "init",
            ["=", ["POSITION", "block_a"], "block_b"],
            "['POSITION', 'block_a'] already has another value",
        ),
        ("init", ["CLEAR", "?x"], "(at init[N][1]): unbound variable '?x'"),
        ("init", ["AND", ["HANDEMPTY"]], "(at init[N][0]): 'and' is not allowed in an initial"),
        (
            "init",
            ["NOT", ["CLEAR", "block_b"]],
            "contradiction: ['CLEAR', 'block_b'] is also given",
        ),
        (
            "goal",
            ["ON", "block_a", "block_b"],
            "goal: ['ON', 'block_a', 'block_b'] (at goal[0]): undeclared predicate 'ON'",
        ),
        (
            "objects",
            ["BLOK", "block_d"],
            "objects[2]: ['BLOK', 'block_d'] (at objects[2][0]): undeclared type 'BLOK'",
        ),
        ("objects", ["BLOCK", "block_a"], "object 'block_a' is declared twice"),
    ],
)
def test_bad_facts_name_the_offending_expression(where: str, bad: object, message: str) -> None:
    domain = parse_domain_file(GRID / "domain.pddl")
    objects, init, goal = _sussman_lists()
    if where == "init":
        message = message.replace("init[N]", f"init[{len(init)}]")
        init.append(bad)
    elif where == "goal":
        goal = bad  # type: ignore[assignment]
    else:
        objects.append(bad)  # type: ignore[arg-type]
    with pytest.raises(FactError) as info:
        problem_from_facts(domain, objects, init, goal)
    assert message in str(info.value)


def test_goal_facts_in_pddl_syntax_extend_or_replace_the_goal() -> None:
    domain = parse_domain_file(GRID / "domain.pddl")
    problem = parse_problem_file(GRID / "sussman.pddl", domain)
    extended = goal_from_text(problem, ["(handempty)"])
    assert isinstance(extended.goal, And) and extended.goal.args[0] == problem.goal
    replaced = goal_from_text(problem, ["(= (position block_c) block_b)"], replace_goal=True)
    assert replaced.goal == Eq(FTerm("position", (Obj("block_c"),)), Obj("block_b"))
    with pytest.raises(PddlError) as info:
        goal_from_text(problem, ["(handempty)", "(clear block_q)"])
    assert str(info.value).startswith("goal_facts[1]:1:8: undeclared object 'block_q'")
    with pytest.raises(FactError):
        goal_from_text(problem, ["(handempty) (handempty)"])
