"""Normalization: negation normal form, flat effects, static symbols and stratification.

The stage between parsing and grounding, after Fast Downward's translator: every
formula is rewritten into negation normal form (``not`` only in front of atoms and
equalities, ``imply`` expanded, nested ``and``/``or`` flattened, constants folded);
every effect becomes a flat :class:`NormEffect` with its universally quantified
variables and its condition; predicates that no effect changes and functions that no
effect assigns are marked static; derived predicates are checked for stratification
(no recursion through negation).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from tmkit.task.errors import PddlError
from tmkit.task.model import (
    FALSE,
    TRUE,
    Action,
    Add,
    And,
    Assign,
    Atom,
    Delete,
    DerivedRule,
    Effect,
    Eq,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    FTerm,
    Imply,
    Not,
    Or,
    Param,
    Problem,
    Term,
    Truth,
    When,
)


def nnf(formula: Formula, negated: bool = False) -> Formula:
    """``formula`` (negated if asked) in negation normal form, flattened and folded."""
    if isinstance(formula, Truth):
        return Truth(formula.value != negated)
    if isinstance(formula, (Atom, Eq)):
        return Not(formula) if negated else formula
    if isinstance(formula, Not):
        return nnf(formula.arg, not negated)
    if isinstance(formula, Imply):
        return nnf(Or((Not(formula.condition), formula.consequence)), negated)
    if isinstance(formula, (And, Or)):
        conjunction = isinstance(formula, And) != negated
        parts = [nnf(arg, negated) for arg in formula.args]
        return conjoin(parts) if conjunction else disjoin(parts)
    if isinstance(formula, (Exists, Forall)):
        universal = isinstance(formula, Forall) != negated
        body = nnf(formula.body, negated)
        if isinstance(body, Truth):
            return body
        return Forall(formula.params, body) if universal else Exists(formula.params, body)
    raise TypeError(f"not a formula: {formula!r}")


def conjoin(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for part in parts:
        if part == FALSE:
            return FALSE
        if part == TRUE:
            continue
        flat.extend(part.args if isinstance(part, And) else (part,))
    if not flat:
        return TRUE
    return flat[0] if len(flat) == 1 else And(tuple(flat))


def disjoin(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for part in parts:
        if part == TRUE:
            return TRUE
        if part == FALSE:
            continue
        flat.extend(part.args if isinstance(part, Or) else (part,))
    if not flat:
        return FALSE
    return flat[0] if len(flat) == 1 else Or(tuple(flat))


def conjuncts(formula: Formula) -> tuple[Formula, ...]:
    if isinstance(formula, And):
        return formula.args
    return () if formula == TRUE else (formula,)


@dataclass(frozen=True)
class NormEffect:
    """One literal effect: under ``forall params``, when ``condition``, do ``kind``.

    ``kind`` is ``"add"`` or ``"del"`` (``atom`` set) or ``"assign"`` (``target`` set,
    ``value`` ``None`` for undefined).
    """

    params: tuple[Param, ...]
    condition: Formula
    kind: str
    atom: Atom | None = None
    target: FTerm | None = None
    value: Term | None = None


@dataclass(frozen=True)
class NormAction:
    name: str
    params: tuple[Param, ...]
    precondition: Formula
    effects: tuple[NormEffect, ...]


@dataclass(frozen=True)
class NormRule:
    predicate: str
    params: tuple[Param, ...]
    body: Formula


@dataclass(frozen=True)
class NormalTask:
    """A problem after normalization; the grounder's input."""

    problem: Problem
    actions: tuple[NormAction, ...]
    rules: tuple[NormRule, ...]
    goal: Formula
    static_predicates: frozenset[str]
    static_functions: frozenset[str]


def flatten_effects(
    effects: Iterable[Effect],
    params: tuple[Param, ...] = (),
    condition: Formula = TRUE,
) -> list[NormEffect]:
    flat: list[NormEffect] = []
    for effect in effects:
        if isinstance(effect, Add):
            flat.append(NormEffect(params, condition, "add", atom=effect.atom))
        elif isinstance(effect, Delete):
            flat.append(NormEffect(params, condition, "del", atom=effect.atom))
        elif isinstance(effect, Assign):
            flat.append(
                NormEffect(params, condition, "assign", target=effect.target, value=effect.value)
            )
        elif isinstance(effect, When):
            inner = conjoin((condition, nnf(effect.condition)))
            if inner != FALSE:
                flat.extend(flatten_effects(effect.effects, params, inner))
        elif isinstance(effect, ForallEffect):
            flat.extend(flatten_effects(effect.effects, params + effect.params, condition))
        else:
            raise TypeError(f"not an effect: {effect!r}")
    return flat


def normalize_action(action: Action) -> NormAction:
    return NormAction(
        action.name,
        action.params,
        nnf(action.precondition),
        tuple(flatten_effects(action.effects)),
    )


def normalize(problem: Problem) -> NormalTask:
    domain = problem.domain
    actions = tuple(normalize_action(a) for a in domain.actions)
    changed: set[str] = set()
    assigned: set[str] = set()
    for action in actions:
        for effect in action.effects:
            if effect.atom is not None:
                changed.add(effect.atom.predicate)
            if effect.target is not None:
                assigned.add(effect.target.function)
    rules = tuple(NormRule(r.predicate, r.params, nnf(r.body)) for r in domain.derived)
    check_stratified(domain.derived)
    derived = domain.derived_predicates()
    static_predicates = frozenset(
        p for p in domain.predicates if p not in changed and p not in derived
    )
    static_functions = frozenset(f for f in domain.functions if f not in assigned)
    return NormalTask(
        problem, actions, rules, nnf(problem.goal), static_predicates, static_functions
    )


def _derived_uses(
    formula: Formula, derived: frozenset[str], negated: bool = False
) -> list[tuple[str, bool]]:
    """Derived predicates used in ``formula`` with whether each use is under negation."""
    if isinstance(formula, Atom):
        return [(formula.predicate, negated)] if formula.predicate in derived else []
    if isinstance(formula, Not):
        return _derived_uses(formula.arg, derived, not negated)
    if isinstance(formula, Imply):
        return _derived_uses(formula.condition, derived, not negated) + _derived_uses(
            formula.consequence, derived, negated
        )
    if isinstance(formula, (And, Or)):
        return [use for arg in formula.args for use in _derived_uses(arg, derived, negated)]
    if isinstance(formula, (Exists, Forall)):
        return _derived_uses(formula.body, derived, negated)
    return []


def check_stratified(rules: tuple[DerivedRule, ...]) -> None:
    """Raise :class:`PddlError` if a derived predicate depends negatively on itself."""
    derived = frozenset(r.predicate for r in rules)
    edges: dict[str, list[tuple[str, bool]]] = {p: [] for p in derived}
    for rule in rules:
        edges[rule.predicate].extend(_derived_uses(rule.body, derived))
    for start in sorted(derived):
        # can ``start`` reach itself along a path with at least one negative edge?
        seen: set[tuple[str, bool]] = set()
        stack = [(target, negative) for target, negative in edges[start]]
        while stack:
            node, negative = stack.pop()
            if node == start and negative:
                raise PddlError(
                    f"derived predicate '{start}' depends on its own negation (through "
                    "a cycle of rules): the rules are not stratified",
                    expected="derived predicates that use negation only of lower strata",
                )
            if (node, negative) in seen:
                continue
            seen.add((node, negative))
            stack.extend((t, negative or n) for t, n in edges.get(node, ()))
