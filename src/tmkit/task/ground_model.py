"""The ground task: indexed fluents and actions with propositional conditions and effects.

What the grounder (:mod:`tmkit.task.grounding`) produces and the planners consume. Only
*changing* facts remain: boolean fluents (``atoms``) and object-valued fluents
(``fluents``, each with the finite set of values it can take); facts that never change
were folded into the formulas. Objects are coded by their index in ``objects``;
``UNDEFINED`` (-1) is the value of an undefined object fluent.

Ground formulas are in negation normal form over :class:`GAtom` (a boolean fluent),
:class:`GValue` (an object fluent has a value), :class:`GSame` (two object fluents
have the same defined value) and :class:`GDerived` (a derived atom). The functions at
the end simulate the task on :class:`GState` values (used to report the states along
a plan); the validator (:mod:`tmkit.task.validator`) checks plans on its own path.
"""

from __future__ import annotations

import functools
from collections.abc import Container, Mapping
from dataclasses import dataclass

from tmkit.task.model import FluentKey, GroundAtom, Problem

UNDEFINED = -1


@dataclass(frozen=True, slots=True)
class GConst:
    value: bool


GTRUE = GConst(True)
GFALSE = GConst(False)


@dataclass(frozen=True, slots=True)
class GAtom:
    index: int


@dataclass(frozen=True, slots=True)
class GValue:
    fluent: int
    value: int


@dataclass(frozen=True, slots=True)
class GSame:
    left: int
    right: int


@dataclass(frozen=True, slots=True)
class GDerived:
    index: int


@dataclass(frozen=True, slots=True)
class GNot:
    arg: GFormula


@dataclass(frozen=True, slots=True)
class GAnd:
    args: tuple[GFormula, ...]


@dataclass(frozen=True, slots=True)
class GOr:
    args: tuple[GFormula, ...]


GFormula = GConst | GAtom | GValue | GSame | GDerived | GNot | GAnd | GOr


@dataclass(frozen=True, slots=True)
class GCopy:
    """An assigned value taken from another object fluent (its value before the action)."""

    fluent: int


ValueExpr = int | GCopy


@dataclass(frozen=True, slots=True)
class GEffect:
    """When ``condition`` holds before the action: delete, add, assign (add wins)."""

    condition: GFormula
    adds: tuple[int, ...] = ()
    dels: tuple[int, ...] = ()
    assigns: tuple[tuple[int, ValueExpr], ...] = ()


@dataclass(frozen=True, slots=True)
class GroundAction:
    name: str
    args: tuple[str, ...]
    precondition: GFormula
    effects: tuple[GEffect, ...]


@dataclass(frozen=True)
class GroundTask:
    """The reachable, simplified ground task of a problem."""

    problem: Problem
    objects: tuple[str, ...]
    atoms: tuple[GroundAtom, ...]
    fluents: tuple[FluentKey, ...]
    domains: tuple[tuple[int, ...], ...]
    derived_atoms: tuple[GroundAtom, ...]
    derived_bodies: tuple[GFormula, ...]
    derived_order: tuple[tuple[int, ...], ...]
    actions: tuple[GroundAction, ...]
    init_atoms: frozenset[int]
    init_values: tuple[int, ...]
    goal: GFormula
    derived_constants: Mapping[GroundAtom, bool]
    constant_atoms: frozenset[GroundAtom]
    constant_values: Mapping[FluentKey, int]

    @functools.cached_property
    def derived_component(self) -> tuple[tuple[int, ...], ...]:
        """The stratum (member of :attr:`derived_order`) of each derived atom."""
        out: list[tuple[int, ...]] = [()] * len(self.derived_atoms)
        for component in self.derived_order:
            for index in component:
                out[index] = component
        return tuple(out)

    def action_index(self) -> dict[tuple[str, tuple[str, ...]], int]:
        return {(a.name, a.args): i for i, a in enumerate(self.actions)}

    def initial_state(self) -> GState:
        return GState(self.init_atoms, self.init_values)


@dataclass(frozen=True, slots=True)
class GState:
    atoms: frozenset[int]
    values: tuple[int, ...]


def holds(formula: GFormula, state: GState, derived: Container[int]) -> bool:
    """Whether ``formula`` holds in ``state``; ``derived`` answers which derived atoms are
    true (a set, or a :class:`DerivedTruth` that evaluates them when asked)."""
    if isinstance(formula, GAtom):
        return formula.index in state.atoms
    if isinstance(formula, GValue):
        return state.values[formula.fluent] == formula.value
    if isinstance(formula, GSame):
        left = state.values[formula.left]
        return left != UNDEFINED and left == state.values[formula.right]
    if isinstance(formula, GDerived):
        return formula.index in derived
    if isinstance(formula, GNot):
        return not holds(formula.arg, state, derived)
    if isinstance(formula, GAnd):
        return all(holds(a, state, derived) for a in formula.args)
    if isinstance(formula, GOr):
        return any(holds(a, state, derived) for a in formula.args)
    return formula.value


class DerivedTruth:
    """The derived atoms of one state, each evaluated when a formula first asks for it
    (with the strata it depends on), so an action or goal that reads two of a task's
    derived atoms costs two bodies, not all of them. Same answers as the eager fixpoint
    over every stratum (``task.derived_order``), which the tests keep as its oracle."""

    __slots__ = ("_known", "_state", "_task")

    def __init__(self, task: GroundTask, state: GState) -> None:
        self._task = task
        self._state = state
        self._known: dict[int, bool] = {}

    def __contains__(self, index: object) -> bool:
        if not isinstance(index, int):
            return False
        known = self._known.get(index)
        if known is None:
            self._evaluate(index)
            known = self._known[index]
        return known

    def _evaluate(self, index: int) -> None:
        task, known = self._task, self._known
        component = task.derived_component[index]
        if len(component) <= 1:
            known[index] = False  # a self-reference reads false: the least fixpoint
            known[index] = holds(task.derived_bodies[index], self._state, self)
            return
        true: set[int] = set()
        stratum = _Stratum(frozenset(component), true, self)
        changed = True
        while changed:
            changed = False
            for member in component:
                if member not in true and holds(task.derived_bodies[member], self._state, stratum):
                    true.add(member)
                    changed = True
        for member in component:
            known[member] = member in true


class _Stratum:
    """A recursive stratum during its fixpoint: its members as found so far, the other
    derived atoms (lower strata) from the state's :class:`DerivedTruth`."""

    __slots__ = ("_lower", "_members", "_true")

    def __init__(self, members: frozenset[int], true: set[int], lower: DerivedTruth) -> None:
        self._members, self._true, self._lower = members, true, lower

    def __contains__(self, index: object) -> bool:
        return index in self._true if index in self._members else index in self._lower


def successor(task: GroundTask, action: GroundAction, state: GState) -> GState | None:
    """The state after ``action``, or ``None`` if it is not applicable in ``state``
    (its precondition fails, or two of its effects assign one fluent different values)."""
    derived = DerivedTruth(task, state)
    if not holds(action.precondition, state, derived):
        return None
    adds: set[int] = set()
    dels: set[int] = set()
    assigned: dict[int, int] = {}
    for effect in action.effects:
        if not holds(effect.condition, state, derived):
            continue
        adds.update(effect.adds)
        dels.update(effect.dels)
        for fluent, expr in effect.assigns:
            value = state.values[expr.fluent] if isinstance(expr, GCopy) else expr
            if assigned.get(fluent, value) != value:
                return None
            assigned[fluent] = value
    values = state.values
    if assigned:
        values = tuple(assigned.get(i, v) for i, v in enumerate(values))
    return GState(frozenset((state.atoms - dels) | adds), values)


def goal_holds(task: GroundTask, state: GState) -> bool:
    return holds(task.goal, state, DerivedTruth(task, state))
