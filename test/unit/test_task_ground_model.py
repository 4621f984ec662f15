"""Derived atoms evaluated on demand (:class:`DerivedTruth`) give the answers of the
eager fixpoint (``derive`` below, the oracle) whatever the order they are asked in: on
random walks of a recursive derived predicate over fluents (``above``) and of the
delivery domain.
(That both agree with the lifted PDDL semantics is checked in ``test_task_grounding``.)"""

from __future__ import annotations

import random
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
from support.task_domains import ABOVE

from tmkit.task import generators
from tmkit.task.domain_parser import parse_domain
from tmkit.task.ground_model import DerivedTruth, GroundTask, GState, holds, successor
from tmkit.task.pipeline import ground_problem
from tmkit.task.problem_parser import parse_problem

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"

ABOVE_PROBLEM = """(define (problem tower) (:domain above) (:objects a b c d e)
  (:init (ontable a) (on b a) (on c b) (ontable d) (on e d) (clear c) (clear e) (handempty))
  (:goal (and (above a e) (above e c))))"""


def derive(task: GroundTask, state: GState) -> frozenset[int]:
    """The derived atoms true in ``state``: every stratum's least fixpoint, in order."""
    true: set[int] = set()
    for component in task.derived_order:
        changed = True
        while changed:
            changed = False
            for index in component:
                if index not in true and holds(task.derived_bodies[index], state, true):
                    true.add(index)
                    changed = len(component) > 1
    return frozenset(true)


def _task(name: str, seed: int) -> GroundTask:
    if name == "above":
        domain = parse_domain(ABOVE, "above.pddl")
        problem = parse_problem(ABOVE_PROBLEM, "tower.pddl", domain)
    else:
        domain = parse_domain((DOMAINS / "delivery" / "domain.pddl").read_text(), "domain.pddl")
        problem = parse_problem(generators.delivery(3, seed % 5 + 1), "problem.pddl", domain)
    task, _ = ground_problem(problem)
    return task


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(["above", "delivery"]), st.integers(0, 10_000))
def test_derived_atoms_on_demand_agree_with_the_fixpoint(name: str, seed: int) -> None:
    task = _task(name, seed)
    assert task.derived_atoms, "the test needs derived atoms that change"
    rng = random.Random(seed)
    state = task.initial_state()
    for _ in range(40):
        eager = derive(task, state)
        lazy = DerivedTruth(task, state)
        order = list(range(len(task.derived_atoms)))
        rng.shuffle(order)
        for k in order:
            assert (k in lazy) == (k in eager), task.derived_atoms[k]
        following = [s for a in task.actions if (s := successor(task, a, state)) is not None]
        if not following:
            break
        state = rng.choice(following)


def test_a_recursive_stratum_is_its_least_fixpoint() -> None:
    task = _task("above", 0)
    truth = DerivedTruth(task, task.initial_state())
    names = {atom: k for k, atom in enumerate(task.derived_atoms)}
    above = {k for atom, k in names.items() if atom[0] == "above"}
    true = {task.derived_atoms[k][1:] for k in above if k in truth}
    assert true == {("b", "a"), ("c", "b"), ("c", "a"), ("e", "d")}
    assert "above" not in truth  # not an index: no derived atom
