"""Normalization and grounding: reachability pruning, static-fact elimination, counts, and
agreement of the ground task with the lifted PDDL semantics on random walks."""

from __future__ import annotations

import random
from itertools import product
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.task import generators
from tmkit.task.domain_parser import parse_domain, parse_domain_file
from tmkit.task.errors import PddlError
from tmkit.task.ground_model import GFALSE, UNDEFINED, GroundTask, GState, goal_holds, successor
from tmkit.task.interpreter import Interpreter, LiftedState
from tmkit.task.model import Problem
from tmkit.task.pipeline import ground_problem, load_problem
from tmkit.task.problem_parser import parse_problem

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"

# Conditional and quantified effects, either types, a copied fluent value, recursive and
# negated derived predicates: the constructs a plain STRIPS walk would not exercise.
KITCHEN = """
(define (domain kitchen)
  (:requirements :typing :object-fluents :derived-predicates :conditional-effects
                 :negative-preconditions :disjunctive-preconditions :quantified-preconditions
                 :equality)
  (:types room item agent)
  (:predicates (door ?a ?b - room) (dirty ?i - item) (lit ?r - room)
               (reach ?a ?b - room) (dark-somewhere))
  (:functions (at ?a - agent) - room (place ?i - item) - (either room agent))
  (:derived (reach ?a ?b - room)
    (or (door ?a ?b) (exists (?c - room) (and (door ?a ?c) (reach ?c ?b)))))
  (:derived (dark-somewhere) (exists (?r - room) (not (lit ?r))))
  (:action walk :parameters (?g - agent ?to - room)
    :precondition (and (not (= (at ?g) ?to))
                       (exists (?from - room) (and (= (at ?g) ?from) (door ?from ?to))))
    :effect (and (assign (at ?g) ?to)
                 (forall (?i - item) (when (= (place ?i) ?g) (not (dirty ?i))))))
  (:action take :parameters (?g - agent ?i - item)
    :precondition (and (= (place ?i) (at ?g)) (forall (?j - item) (not (= (place ?j) ?g))))
    :effect (assign (place ?i) ?g))
  (:action drop :parameters (?g - agent ?i - item)
    :precondition (= (place ?i) ?g)
    :effect (and (assign (place ?i) (at ?g)) (when (not (lit (at ?g))) (dirty ?i))))
  (:action switch :parameters (?g - agent ?r - room)
    :precondition (and (= (at ?g) ?r) (or (dark-somewhere) (lit ?r)))
    :effect (and (when (lit ?r) (not (lit ?r))) (when (not (lit ?r)) (lit ?r)))))
"""
KITCHEN_PROBLEM = """
(define (problem k1) (:domain kitchen)
  (:objects hall den cellar attic - room  cup plate - item  robot - agent)
  (:init (door hall den) (door den hall) (door den cellar) (door cellar den) (lit hall)
         (= (at robot) hall) (= (place cup) den) (= (place plate) cellar) (dirty plate))
  (:goal (and (= (place plate) hall) (not (dirty plate)))))
"""


def _problem(name: str, seed: int) -> Problem:
    texts = {
        "blocksworld": lambda: generators.blocksworld(3 + seed % 3, seed),
        "logistics": lambda: generators.logistics(2, 1 + seed % 2, seed, locations_per_city=2),
        "hanoi": lambda: generators.hanoi(2 + seed % 2),
        "grid-blocksworld": lambda: generators.grid_blocksworld(2 + seed % 2, seed, size=3),
        "delivery": lambda: generators.delivery(1 + seed % 2, seed),
    }
    if name == "kitchen":
        return parse_problem(KITCHEN_PROBLEM, "k.pddl", parse_domain(KITCHEN, "kitchen.pddl"))
    domain = parse_domain_file(DOMAINS / name / "domain.pddl")
    return parse_problem(texts[name](), f"{name}.pddl", domain)


def _lifted_applicable(interp: Interpreter, state: LiftedState) -> set[tuple[str, ...]]:
    found = set()
    for action in interp.problem.domain.actions:
        for combo in product(*(interp.objects_of(p.types) for p in action.params)):
            binding = dict(zip((p.name for p in action.params), combo, strict=True))
            if isinstance(interp.apply(action, binding, state), LiftedState):
                found.add((action.name, *combo))
    return found


def _same_state(task: GroundTask, ground: GState, lifted: LiftedState) -> bool:
    atoms = {task.atoms[i] for i in ground.atoms}
    lifted_changing = {a for a in lifted.atoms if a in set(task.atoms)}
    values = lifted.value_map()
    decoded = {
        key: (None if v == UNDEFINED else task.objects[v])
        for key, v in zip(task.fluents, ground.values, strict=True)
    }
    return atoms == lifted_changing and all(values.get(k) == v for k, v in decoded.items())


@settings(max_examples=30, deadline=None)
@given(
    st.sampled_from(
        ["blocksworld", "logistics", "hanoi", "grid-blocksworld", "delivery", "kitchen"]
    ),
    st.integers(0, 10_000),
)
def test_ground_task_agrees_with_the_lifted_semantics_on_random_walks(name: str, seed: int) -> None:
    problem = _problem(name, seed)
    task, _ = ground_problem(problem)
    interp = Interpreter(problem)
    rng = random.Random(seed)
    ground_state = task.initial_state()
    lifted_state = interp.initial_state()
    for _ in range(12):
        assert _same_state(task, ground_state, lifted_state)
        # the folded goal (and the derived atoms in it) agree with the lifted goal
        assert goal_holds(task, ground_state) == interp.goal_holds(lifted_state)
        ground_next = {}
        for action in task.actions:
            after = successor(task, action, ground_state)
            if after is not None:
                ground_next[(action.name, *action.args)] = after
        # the same actions apply: pruning removed none that can apply, simplification
        # changed no precondition
        assert set(ground_next) == _lifted_applicable(interp, lifted_state)
        if not ground_next:
            break
        key = rng.choice(sorted(ground_next))
        ground_state = ground_next[key]
        action = problem.domain.action(key[0])
        assert action is not None
        after = interp.apply(action, interp.bind(action, key[1:]) or {}, lifted_state)
        assert isinstance(after, LiftedState)
        lifted_state = after


def test_values_copied_from_other_fluents_are_reached() -> None:
    # unloading puts a package where the truck is: the truck reaches its places later
    # than the unload action is first found, and the grounder must not miss them
    domain = parse_domain_file(DOMAINS / "delivery/domain.pddl")
    for seed in range(1, 9):
        problem = parse_problem(generators.delivery(2, seed), "d.pddl", domain)
        task, _ = ground_problem(problem)
        assert task.goal != GFALSE
        places = set(problem.objects_of(("place",)))
        for key, domain_codes in zip(task.fluents, task.domains, strict=True):
            if key[0] == "package-at":
                assert places <= {task.objects[c] for c in domain_codes if c >= 0}


def test_grounding_reports_its_counts() -> None:
    problem, _ = load_problem(
        DOMAINS / "blocksworld/domain.pddl", DOMAINS / "blocksworld/sussman.pddl"
    )
    task, stats = ground_problem(problem)
    counts = stats.counts()
    # 3 pick-up, 3 put-down, 9 stack, 9 unstack; 3 clear + 3 ontable + 3 holding + 9 on + handempty
    assert (counts["actions"], counts["atoms"], counts["fluents"]) == (24, 19, 0)
    assert [s.name for s in stats.stages] == ["normalize", "ground"]
    assert len(task.actions) == 24 and len(task.atoms) == 19


def test_the_baxter_sussman_grid_grounds_to_the_reachable_part() -> None:
    problem, _ = load_problem(
        DOMAINS / "grid-blocksworld/domain.pddl", DOMAINS / "grid-blocksworld/sussman.pddl"
    )
    _, stats = ground_problem(problem)
    counts = stats.counts()
    # pick-up and put-down: 3 blocks x 49 cells; stack and unstack: 3 x 2 blocks (not on itself)
    assert counts["actions"] == 2 * 3 * 49 + 2 * 3 * 2
    assert counts["fluents"] == 3 and counts["atoms"] == 49 + 3 + 3 + 1
    assert stats.seconds("ground") < 5.0  # generous: speed is measured by the benchmark


def test_static_facts_are_folded_away() -> None:
    problem, _ = load_problem(DOMAINS / "hanoi/domain.pddl", DOMAINS / "hanoi/hanoi-3.pddl")
    task, _ = ground_problem(problem)
    assert not any(atom[0] == "smaller" for atom in task.atoms)
    # a disc only moves onto larger discs or pegs: (move d3 ?from d1) is never built
    assert not any(
        a.name == "move" and a.args[0] == "d3" and a.args[2] in ("d1", "d2") for a in task.actions
    )
    # peg1 becomes clear when d3 leaves it: a changing atom, kept
    assert ("clear", "peg1") in task.atoms


def test_unreachable_actions_are_pruned() -> None:
    text = """(define (domain rooms) (:requirements :strips)
      (:predicates (at ?r) (door ?a ?b) (key ?d) (open ?d))
      (:action go :parameters (?a ?b) :precondition (and (at ?a) (door ?a ?b))
        :effect (and (not (at ?a)) (at ?b)))
      (:action unlock :parameters (?d) :precondition (key ?d) :effect (open ?d)))"""
    problem = parse_problem(
        """(define (problem p) (:domain rooms) (:objects r1 r2 r3 d)
        (:init (at r1) (door r1 r2) (door r2 r1) (door r3 r1)) (:goal (at r2)))""",
        "p.pddl",
        parse_domain(text, "rooms.pddl"),
    )
    task, stats = ground_problem(problem)
    names = {(a.name, a.args) for a in task.actions}
    assert names == {("go", ("r1", "r2")), ("go", ("r2", "r1"))}  # not from r3, no unlock
    assert {a for a in task.atoms} == {("at", "r1"), ("at", "r2")}
    assert stats.counts()["candidate_bindings"] >= 2


def test_static_derived_predicates_are_computed_once() -> None:
    problem, _ = load_problem(DOMAINS / "delivery/domain.pddl", DOMAINS / "delivery/small.pddl")
    task, _ = ground_problem(problem)
    # CONNECTED is the closure of the static ROAD relation: folded into constants
    assert not any(atom[0] == "connected" for atom in task.derived_atoms)
    assert task.derived_constants[("connected", "depot", "hub")] is True
    assert {atom[0] for atom in task.derived_atoms} == {"delivered", "full"}
    # every derived atom left is defined over changing fluents
    assert all(task.derived_bodies)


def test_derived_predicates_that_depend_on_their_own_negation_are_rejected() -> None:
    text = """(define (domain loop) (:requirements :derived-predicates :negative-preconditions)
      (:predicates (p) (q))
      (:derived (p) (not (q))) (:derived (q) (p))
      (:action a :parameters () :precondition (p) :effect (and)))"""
    problem = parse_problem(
        "(define (problem x) (:domain loop) (:goal (p)))", "x.pddl", parse_domain(text, "loop.pddl")
    )
    try:
        ground_problem(problem)
    except PddlError as error:
        assert "not stratified" in str(error)
    else:  # pragma: no cover - the assertion above is the test
        raise AssertionError("expected a stratification error")


def test_goal_unreachable_in_the_relaxation_grounds_to_false() -> None:
    problem, _ = load_problem(
        DOMAINS / "blocksworld/domain.pddl", DOMAINS / "blocksworld/sussman.pddl"
    )
    text = "(define (problem p) (:domain blocksworld) (:objects a - block) (:init (clear a))"
    text += " (:goal (holding a)))"
    stuck = parse_problem(text, "p.pddl", problem.domain)  # no hand, no table: nothing applies
    task, _ = ground_problem(stuck)
    assert task.goal == GFALSE and not task.actions
