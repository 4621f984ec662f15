"""Binary invariants hold in every reachable state, and include the ones planning needs."""

from __future__ import annotations

from collections import deque
from pathlib import Path

import pytest

from tmkit.task import generators
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.ground_model import GroundTask, GState, successor
from tmkit.task.invariants import Invariants, binary_invariants
from tmkit.task.pipeline import ground_problem
from tmkit.task.problem_parser import parse_problem

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"
CASES = {
    "blocksworld": lambda: generators.blocksworld(4, 3),
    "logistics": lambda: generators.logistics(2, 2, 1),
    "hanoi": lambda: generators.hanoi(3),
    "grid-blocksworld": lambda: generators.grid_blocksworld(3, 2, size=3),
    "delivery": lambda: generators.delivery(2, 4),
}


def _task(name: str) -> GroundTask:
    domain = parse_domain_file(DOMAINS / name / "domain.pddl")
    task, _ = ground_problem(parse_problem(CASES[name](), f"{name}.pddl", domain))
    return task


def _literal_holds(invariants: Invariants, literal: int, state: GState) -> bool:
    fact = invariants.facts[literal // 2]
    value = fact[1] in state.atoms if fact[0] == "p" else state.values[fact[1]] == fact[-1]
    return value != bool(literal % 2)


def _reachable(task: GroundTask, limit: int = 20_000) -> list[GState]:
    start = task.initial_state()
    seen = {start}
    queue = deque([start])
    while queue and len(seen) < limit:
        state = queue.popleft()
        for action in task.actions:
            after = successor(task, action, state)
            if after is not None and after not in seen:
                seen.add(after)
                queue.append(after)
    return list(seen)


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_kept_clause_holds_in_every_reachable_state(name: str) -> None:
    task = _task(name)
    invariants = binary_invariants(task)
    states = _reachable(task)
    assert len(states) > 10
    for l1, l2 in invariants.clauses:
        assert all(
            _literal_holds(invariants, l1, s) or _literal_holds(invariants, l2, s) for s in states
        )


def test_blocksworld_invariants_say_the_hand_holds_one_block() -> None:
    task = _task("blocksworld")
    invariants = binary_invariants(task)
    index = {atom: i for i, atom in enumerate(task.atoms)}
    mutexes = {(a // 2, b // 2) for a, b in invariants.clauses if a % 2 and b % 2}
    holding = [index[a] for a in task.atoms if a[0] == "holding"]
    for i in holding:
        assert tuple(sorted((i, index[("handempty",)]))) in mutexes
        for j in holding:
            if i < j:
                assert (i, j) in mutexes


def test_grid_invariants_tie_a_held_block_to_an_undefined_position() -> None:
    task = _task("grid-blocksworld")
    invariants = binary_invariants(task)
    facts = {fact: k for k, fact in enumerate(invariants.facts)}
    fluent = task.fluents.index(("position", "block_a"))
    held = facts[("p", task.atoms.index(("holding", "block_a")))]
    undefined = facts[("f", fluent, -1)]
    # holding block_a -> position block_a undefined: the clause (¬held ∨ undefined)
    assert tuple(sorted((2 * held + 1, 2 * undefined))) in invariants.clauses
