"""Plans at the level of the ground task: action elimination keeps plans valid and
leaves no removable detour, states are spelled completely, and a forbidden operator
rendered once for every step is the same text as rendered step by step."""

from __future__ import annotations

import random
from collections.abc import Sequence
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.task import generators
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.ground_constraints import (
    GroundForbid,
    Spelling,
    abstract_state,
    eliminate_redundant,
    make_plan,
    simulate,
)
from tmkit.task.ground_model import GAtom, GNot, GroundTask, GState, goal_holds, successor
from tmkit.task.pipeline import ground_problem
from tmkit.task.problem_parser import parse_problem
from tmkit.task.smt_constraints import forbid_template, forbid_text
from tmkit.task.smt_encoding import Encoder
from tmkit.task.smt_text import conj, neg
from tmkit.task.step_order import step_order
from tmkit.task.validator import validate

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"


def _task(blocks: int, seed: int) -> GroundTask:
    domain = parse_domain_file(DOMAINS / "blocksworld/domain.pddl")
    problem = parse_problem(generators.blocksworld(blocks, seed), "p.pddl", domain)
    task, _ = ground_problem(problem)
    return task


def _walk(task: GroundTask, rng: random.Random, steps: int) -> list[int]:
    """A random applicable action sequence."""
    state = task.initial_state()
    actions: list[int] = []
    for _ in range(steps):
        choices = [j for j, a in enumerate(task.actions) if successor(task, a, state) is not None]
        if not choices:
            break
        j = rng.choice(choices)
        after = successor(task, task.actions[j], state)
        assert after is not None
        actions.append(j)
        state = after
    return actions


def _with_detours(task: GroundTask, seed: int) -> list[int]:
    """A goal-reaching plan with random detours: a random walk, then a plan from its end
    found by breadth-first search on the ground task."""
    rng = random.Random(seed)
    walk = _walk(task, rng, rng.randint(0, 6))
    start = simulate(task, walk)[-1]
    frontier: list[tuple[GState, list[int]]] = [(start, [])]
    seen = {start}
    while frontier:
        state, path = frontier.pop(0)
        if goal_holds(task, state):
            return walk + path
        for j, action in enumerate(task.actions):
            after = successor(task, action, state)
            if after is not None and after not in seen:
                seen.add(after)
                frontier.append((after, [*path, j]))
    raise AssertionError("no plan")


def _removable(task: GroundTask, plan: Sequence[int], i: int) -> bool:
    """Whether dropping action ``i`` (and the later ones it enables) still reaches the goal."""
    state = task.initial_state()
    for k, j in enumerate(plan):
        if k == i:
            continue
        after = successor(task, task.actions[j], state)
        if after is None:
            if k < i:
                return False
            continue
        state = after
    return goal_holds(task, state)


@settings(max_examples=20, deadline=None)
@given(st.integers(3, 4), st.integers(0, 10_000))
def test_elimination_gives_a_valid_plan_without_removable_actions(blocks: int, seed: int) -> None:
    task = _task(blocks, seed)
    plan = _with_detours(task, seed)
    shorter, states = eliminate_redundant(task, plan, lambda p, s: True, simulate(task, plan))
    assert len(shorter) <= len(plan)
    assert states == simulate(task, shorter) and goal_holds(task, states[-1])
    assert not any(_removable(task, shorter, i) for i in range(len(shorter)))
    # the states passed in or simulated give the same answer
    assert eliminate_redundant(task, plan, lambda p, s: True) == (shorter, states)
    steps = list(range(len(shorter)))
    built = make_plan(task, shorter, steps, len(shorter), "test", states)
    assert validate(task.problem, built).valid


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_elimination_keeps_what_the_caller_rejects_dropping(seed: int) -> None:
    task = _task(3, seed)
    plan = _with_detours(task, seed)
    kept, _ = eliminate_redundant(task, plan, lambda p, s: len(p) == len(plan))
    assert kept == plan


@settings(max_examples=20, deadline=None)
@given(st.integers(2, 5), st.integers(0, 10_000))
def test_states_are_spelled_completely(blocks: int, seed: int) -> None:
    task = _task(blocks, seed)
    names = Spelling.of(task)
    for state in simulate(task, _walk(task, random.Random(seed), 5)):
        abstract = abstract_state(task, state, names)
        assert abstract == abstract_state(task, state)
        assert abstract.true_atoms | abstract.false_atoms == frozenset(names.atoms)
        assert not abstract.true_atoms & abstract.false_atoms
        assert abstract.true_atoms == {names.atoms[i] for i in state.atoms}


@settings(max_examples=15, deadline=None)
@given(st.sampled_from(["sequential", "parallel"]), st.integers(0, 10_000))
def test_a_forbid_template_is_the_step_by_step_text(encoding: str, seed: int) -> None:
    task = _task(4, seed)
    order = step_order(task) if encoding == "parallel" else None
    encoder = Encoder(task, encoding, order)
    rng = random.Random(seed)
    j = rng.randrange(len(task.actions))
    atoms = rng.sample(range(len(task.atoms)), min(6, len(task.atoms)))
    literals = tuple(GAtom(i) if rng.random() < 0.5 else GNot(GAtom(i)) for i in atoms)
    forbid = GroundForbid(j, literals)
    template = forbid_template(encoder, forbid)
    for t in range(4):
        view = encoder.view_before(j, t)
        parts = [encoder.action_name(j, t)]
        parts += [encoder.render.formula(lit, view) for lit in literals]
        assert forbid_text(encoder, forbid, t) == encoder.instantiate(template, t)
        assert encoder.instantiate(template, t) == neg(conj(parts))
