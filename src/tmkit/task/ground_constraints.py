"""Constraints and plans at the level of the ground task, shared by the planners.

:func:`resolve` turns a named constraint (:mod:`tmkit.task.constraints`) into indices of
the ground task, checking every name; a constraint that can never be violated (its
operator is unreachable, its partial state contradicts a fact that never changes)
resolves to ``None``. :func:`make_plan` simulates a sequence of ground actions and
builds the :class:`~tmkit.task.plans.Plan` with the state before every step;
:func:`violated` checks a plan against a ground constraint on that same path, so a
planner can verify what it returns.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from tmkit.errors import one_of
from tmkit.task.constraints import (
    AtomLiteral,
    Constraint,
    ForbidOperator,
    ForbidPlan,
    Literal,
    Occurrence,
    StateFormula,
)
from tmkit.task.errors import ConstraintError, TaskError
from tmkit.task.ground_formulas import g_and
from tmkit.task.ground_model import (
    UNDEFINED,
    DerivedTruth,
    GAtom,
    GFormula,
    GNot,
    GroundTask,
    GState,
    GValue,
    goal_holds,
    holds,
    successor,
)
from tmkit.task.grounding import ground_formula
from tmkit.task.plans import AbstractState, Operator, Plan, PlanStep


@dataclass(frozen=True)
class GroundForbid:
    """Action ``action`` is not taken where every literal in ``literals`` holds."""

    action: int
    literals: tuple[GFormula, ...]


@dataclass(frozen=True)
class GroundForbidPlan:
    actions: tuple[int, ...]


@dataclass(frozen=True)
class GroundStateFormula:
    formula: GFormula
    when: Occurrence


GroundConstraint = GroundForbid | GroundForbidPlan | GroundStateFormula


class TaskNames:
    """Name lookups of a ground task (built once per session)."""

    def __init__(self, task: GroundTask) -> None:
        self.task = task
        self.actions = task.action_index()
        self.atoms = {atom: i for i, atom in enumerate(task.atoms)}
        self.fluents = {key: i for i, key in enumerate(task.fluents)}
        self.codes = {name: i for i, name in enumerate(task.objects)}

    def action(self, operator: Operator) -> int | None:
        """The index of a ground action, ``None`` if it is valid but unreachable."""
        key = operator.key
        found = self.actions.get((key[0], key[1:]))
        if found is not None:
            return found
        problem = self.task.problem
        action = problem.domain.action(key[0])
        if action is None:
            raise ConstraintError(
                f"operator {operator}: unknown action '{operator.name}'",
                expected=one_of(problem.domain.spell(a.name) for a in problem.domain.actions),
            )
        if len(key) - 1 != len(action.params) or any(a not in problem.objects for a in key[1:]):
            raise ConstraintError(
                f"operator {operator}: wrong arguments for '{operator.name}'",
                expected=f"{len(action.params)} objects of the problem",
            )
        return None

    def literal(self, literal: Literal) -> GFormula | bool:
        """A literal as a ground formula, or the constant truth value it has."""
        problem = self.task.problem
        domain = problem.domain
        if isinstance(literal, AtomLiteral):
            atom = literal.atom
            predicate = domain.predicates.get(atom[0])
            if predicate is None or len(atom) - 1 != len(predicate.params):
                raise ConstraintError(
                    f"fact {atom}: unknown predicate or wrong arity",
                    expected=one_of(domain.predicates),
                )
            if atom[0] in domain.derived_predicates():
                raise ConstraintError(
                    f"fact {atom}: derived facts cannot be part of a partial state",
                    expected="facts of basic predicates",
                )
            self._objects(atom[1:], atom)
            index = self.atoms.get(atom)
            if index is None:
                return (atom in problem.init_atoms) == literal.value
            return GAtom(index) if literal.value else GNot(GAtom(index))
        key = literal.fluent
        function = domain.functions.get(key[0])
        if function is None or len(key) - 1 != len(function.params):
            raise ConstraintError(
                f"fluent {key}: unknown function or wrong arity", expected=one_of(domain.functions)
            )
        self._objects(key[1:], key)
        if literal.value is not None:
            self._objects((literal.value,), key)
        code = UNDEFINED if literal.value is None else self.codes[literal.value]
        index = self.fluents.get(key)
        if index is None:
            constant = problem.init_values.get(key)
            return (constant == literal.value) == literal.equal
        if code not in self.task.domains[index]:
            return not literal.equal
        test = GValue(index, code)
        return test if literal.equal else GNot(test)

    def _objects(self, names: Sequence[str], where: object) -> None:
        for name in names:
            if name not in self.task.problem.objects:
                raise ConstraintError(
                    f"{where}: unknown object '{name}'", expected=one_of(self.task.problem.objects)
                )


def resolve(names: TaskNames, constraint: Constraint) -> GroundConstraint | None:
    if isinstance(constraint, ForbidOperator):
        action = names.action(constraint.operator)
        literals: list[GFormula] = []
        vacuous = action is None
        for literal in constraint.state:
            ground = names.literal(literal)
            if ground is False:
                vacuous = True
            elif not isinstance(ground, bool):
                literals.append(ground)
        if vacuous or action is None:
            return None
        return GroundForbid(action, tuple(dict.fromkeys(literals)))
    if isinstance(constraint, ForbidPlan):
        indices = [names.action(op) for op in constraint.operators]
        if any(i is None for i in indices):
            return None
        return GroundForbidPlan(tuple(i for i in indices if i is not None))
    if isinstance(constraint, StateFormula):
        return GroundStateFormula(ground_formula(names.task, constraint.formula), constraint.when)
    raise TaskError(f"not a constraint: {constraint!r}")


def simulate(task: GroundTask, actions: Sequence[int]) -> list[GState]:
    """The states along a plan: before each action, then the final one."""
    state = task.initial_state()
    states = [state]
    for index in actions:
        after = successor(task, task.actions[index], state)
        if after is None:
            raise TaskError(
                f"internal error: planned action {index} "
                f"({task.actions[index].name} {' '.join(task.actions[index].args)}) "
                "is not applicable"
            )
        state = after
        states.append(state)
    return states


def eliminate_redundant(
    task: GroundTask,
    actions: Sequence[int],
    acceptable: Callable[[Sequence[int], Sequence[GState]], bool],
    states: Sequence[GState] | None = None,
) -> tuple[list[int], list[GState]]:
    """Action elimination (Nakhost and Müller 2010): try to drop each action together
    with the later actions that become inapplicable without it; keep the shorter plan
    when it still reaches the goal and ``acceptable`` agrees. Returns the plan and its
    states (``states``: those of ``actions``, if already simulated). Parallel plans from
    SAT encodings carry such detours; each one would cost the task–motion loop a motion
    plan. The states before action ``i`` do not change when it is dropped, so each try
    simulates only the rest of the plan."""
    plan = list(actions)
    path = list(simulate(task, plan) if states is None else states)
    i = 0
    while i < len(plan):
        state = path[i]
        kept = plan[:i]
        tried = path[: i + 1]
        for index in plan[i + 1 :]:
            after = successor(task, task.actions[index], state)
            if after is None:
                continue  # became inapplicable without action i: drop it too
            kept.append(index)
            state = after
            tried.append(state)
        if goal_holds(task, state) and acceptable(kept, tried):
            plan, path = kept, tried
        else:
            i += 1
    return plan, path


def violated(
    task: GroundTask, constraint: GroundConstraint, actions: Sequence[int], states: Sequence[GState]
) -> bool:
    if isinstance(constraint, GroundForbid):
        test = g_and(constraint.literals)
        return any(
            a == constraint.action and holds(test, states[i], DerivedTruth(task, states[i]))
            for i, a in enumerate(actions)
        )
    if isinstance(constraint, GroundForbidPlan):
        return tuple(actions) == constraint.actions
    truths = [holds(constraint.formula, s, DerivedTruth(task, s)) for s in states]
    if constraint.when is Occurrence.ALWAYS:
        return not all(truths)
    if constraint.when is Occurrence.NEVER:
        return any(truths)
    if constraint.when is Occurrence.FINAL:
        return not truths[-1]
    return not any(truths)


@dataclass(frozen=True)
class Spelling:
    """The declared spellings of a task's atoms, fluents and objects (built once per plan
    or session, so that states are spelled without a name lookup per fact)."""

    atoms: tuple[tuple[str, ...], ...]
    all_atoms: frozenset[tuple[str, ...]]
    fluents: tuple[tuple[str, ...], ...]
    objects: tuple[str, ...]

    @staticmethod
    def of(task: GroundTask) -> Spelling:
        spell = task.problem.spell
        atoms = tuple(tuple(spell(n) for n in atom) for atom in task.atoms)
        fluents = tuple(tuple(spell(n) for n in key) for key in task.fluents)
        return Spelling(atoms, frozenset(atoms), fluents, tuple(spell(o) for o in task.objects))


def abstract_state(
    task: GroundTask, state: GState, spelling: Spelling | None = None
) -> AbstractState:
    names = Spelling.of(task) if spelling is None else spelling
    true_atoms = frozenset(names.atoms[i] for i in state.atoms)
    values = {
        key: (None if v == UNDEFINED else names.objects[v])
        for key, v in zip(names.fluents, state.values, strict=True)
    }
    return AbstractState(true_atoms, names.all_atoms - true_atoms, values)


def operator_of(task: GroundTask, index: int) -> Operator:
    action = task.actions[index]
    spell = task.problem.spell
    return Operator(spell(action.name), tuple(spell(a) for a in action.args))


def make_plan(
    task: GroundTask,
    actions: Sequence[int],
    steps: Sequence[int],
    horizon: int,
    planner: str,
    states: Sequence[GState] | None = None,
    spelling: Spelling | None = None,
) -> Plan:
    """The plan of ``actions`` (``steps[i]``: the horizon step of action ``i``); ``states``
    are the states along it if already simulated, ``spelling`` the task's names if known."""
    if states is None:
        states = simulate(task, actions)
    names = Spelling.of(task) if spelling is None else spelling
    plan_steps = tuple(
        PlanStep(operator_of(task, a), abstract_state(task, states[i], names), steps[i])
        for i, a in enumerate(actions)
    )
    return Plan(plan_steps, abstract_state(task, states[-1], names), horizon, planner)
