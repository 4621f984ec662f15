"""Fixed-seed generators: the same arguments give the same problem, and it is solvable."""

from __future__ import annotations

from pathlib import Path

import pytest

from tmkit.task import generators
from tmkit.task.bfs import breadth_first_plan
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.errors import TaskError
from tmkit.task.problem_parser import parse_problem

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"
SMALL = {
    "blocksworld": lambda seed: generators.blocksworld(4, seed),
    "logistics": lambda seed: generators.logistics(2, 2, seed),
    "hanoi": lambda seed: generators.hanoi(3),
    "grid-blocksworld": lambda seed: generators.grid_blocksworld(2, seed, size=2),
    "delivery": lambda seed: generators.delivery(1, seed, trucks=1),
}


@pytest.mark.parametrize("name", sorted(SMALL))
def test_same_seed_same_text_and_the_problem_is_solvable(name: str) -> None:
    make = SMALL[name]
    assert make(5) == make(5)
    if name != "hanoi":
        assert any(make(5) != make(seed) for seed in range(6, 12))
    domain = parse_domain_file(DOMAINS / name / "domain.pddl")
    problem = parse_problem(make(5), f"{name}.pddl", domain)
    assert breadth_first_plan(problem) is not None


def test_blocksworld_states_are_towers_of_every_block() -> None:
    domain = parse_domain_file(DOMAINS / "blocksworld/domain.pddl")
    problem = parse_problem(generators.blocksworld(9, 4), "b.pddl", domain)
    below = {a[1]: a[2] for a in problem.init_atoms if a[0] == "on"}
    table = {a[1] for a in problem.init_atoms if a[0] == "ontable"}
    assert len(below) + len(table) == 9 and not set(below) & table
    clear = {a[1] for a in problem.init_atoms if a[0] == "clear"}
    assert clear == set(problem.objects) - set(below.values())


def test_bad_sizes_are_rejected() -> None:
    with pytest.raises(TaskError):
        generators.blocksworld(0, 1)
    with pytest.raises(TaskError):
        generators.grid_blocksworld(20, 1, size=2)
