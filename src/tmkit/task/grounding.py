"""Grounding: reachable actions and derived atoms as a simplified :class:`GroundTask`.

Runs after :func:`tmkit.task.reachability.reachable`. Facts are classified once
(:class:`~tmkit.task.fact_grounding.Grounder`): atoms
of static predicates, and atoms or fluents that no reachable effect changes, are
constants folded into the formulas (static-fact elimination); the rest become the
task's indexed fluents. Quantifiers are expanded over the typed objects, function
terms are expanded into cases over the values their fluents can take, and every
formula is simplified; actions whose precondition becomes false, or that change
nothing, are pruned. Derived atoms whose definition folds to a constant disappear,
and the rest are ordered into strata (strongly connected components).
"""

from __future__ import annotations

from dataclasses import dataclass

from tmkit.task.fact_grounding import Grounder
from tmkit.task.ground_formulas import (
    components,
    g_or,
    reads_state,
    static_holds,
    substitute,
)
from tmkit.task.ground_model import (
    GFALSE,
    GEffect,
    GFormula,
    GroundAction,
    GroundTask,
)
from tmkit.task.model import (
    Formula,
)
from tmkit.task.normalize import NormalTask, nnf
from tmkit.task.reachability import Reached


@dataclass(frozen=True)
class GroundingCounts:
    """How much the grounder saw and kept (reported by the pipeline's statistics)."""

    relaxed_rounds: int
    candidate_bindings: int
    reachable_bindings: int
    actions: int
    pruned_actions: int
    atoms: int
    fluents: int
    derived_atoms: int
    constant_atoms: int


def ground(task: NormalTask, reached: Reached) -> tuple[GroundTask, GroundingCounts]:
    grounder = Grounder.classify(task, reached)
    problem = task.problem
    # derived atoms: bodies, strata, constants folded
    derived_atoms = list(grounder.derived_index)
    bodies: list[GFormula] = [GFALSE] * len(derived_atoms)
    for rule, keys in zip(task.rules, reached.rule_bindings, strict=True):
        for key in keys:
            binding = dict(zip((p.name for p in rule.params), key, strict=True))
            index = grounder.derived_index[(rule.predicate, *key)]
            bodies[index] = g_or((bodies[index], grounder.formula(rule.body, binding)))
    constants: dict[int, bool] = {}
    kept_order: list[tuple[int, ...]] = []
    identity = {i: i for i in range(len(bodies))}
    for component in components(bodies):
        for index in component:
            bodies[index] = substitute(bodies[index], constants, identity)
        if all(not reads_state(bodies[i]) for i in component):
            # defined by constants and each other only: its least fixpoint is static
            true: set[int] = set()
            changed = True
            while changed:
                changed = False
                for index in component:
                    if index not in true and static_holds(bodies[index], true):
                        true.add(index)
                        changed = True
            constants.update((index, index in true) for index in component)
            continue
        kept_order.append(component)
    kept = [i for component in kept_order for i in component]
    renumber = {old: new for new, old in enumerate(kept)}
    final_bodies = tuple(substitute(bodies[old], constants, renumber) for old in kept)
    final_order = tuple(tuple(renumber[i] for i in component) for component in kept_order)

    actions: list[GroundAction] = []
    reachable_bindings = 0
    for action, keys in zip(task.actions, reached.action_bindings, strict=True):
        for key in keys:
            reachable_bindings += 1
            binding = dict(zip((p.name for p in action.params), key, strict=True))
            pre = substitute(grounder.formula(action.precondition, binding), constants, renumber)
            if pre == GFALSE:
                continue
            effects = tuple(
                GEffect(substitute(e.condition, constants, renumber), e.adds, e.dels, e.assigns)
                for e in grounder.effects(action.effects, binding)
            )
            effects = tuple(e for e in effects if e.condition != GFALSE)
            if not effects:
                continue
            actions.append(GroundAction(action.name, key, pre, effects))
    goal = substitute(grounder.formula(task.goal, {}), constants, renumber)
    constant_atoms = frozenset(
        a
        for a in problem.init_atoms
        if a[0] not in task.static_predicates and a not in grounder.atom_index
    )
    constant_values = {
        k: grounder.code[v]
        for k, v in problem.init_values.items()
        if k not in grounder.fluent_index
    }
    ground_task = GroundTask(
        problem=problem,
        objects=grounder.objects,
        atoms=tuple(grounder.atom_index),
        fluents=tuple(grounder.fluent_index),
        domains=grounder.domains,
        derived_atoms=tuple(derived_atoms[old] for old in kept),
        derived_bodies=final_bodies,
        derived_order=final_order,
        actions=tuple(actions),
        init_atoms=frozenset(
            grounder.atom_index[a] for a in problem.init_atoms if a in grounder.atom_index
        ),
        init_values=tuple(
            grounder._code(problem.init_values.get(key)) for key in grounder.fluent_index
        ),
        goal=goal,
        derived_constants={derived_atoms[i]: value for i, value in constants.items()},
        constant_atoms=constant_atoms,
        constant_values=constant_values,
    )
    counts = GroundingCounts(
        relaxed_rounds=reached.rounds,
        candidate_bindings=reached.candidates,
        reachable_bindings=reachable_bindings,
        actions=len(actions),
        pruned_actions=reachable_bindings - len(actions),
        atoms=len(ground_task.atoms),
        fluents=len(ground_task.fluents),
        derived_atoms=len(ground_task.derived_atoms),
        constant_atoms=len(constant_atoms),
    )
    return ground_task, counts


def ground_formula(task: GroundTask, formula: Formula) -> GFormula:
    """A closed lifted formula of the task's problem (a goal, a state constraint) as a
    ground formula over the task's fluents."""
    return Grounder.of_task(task).formula(nnf(formula), {})
