"""A direct interpreter of the lifted PDDL semantics, for checking plans.

The validator (:mod:`tmkit.task.validator`) and the breadth-first reference planner
(:mod:`tmkit.task.bfs`) run on this code path, which shares nothing with the planners but
the parsed model: no normalization, no grounding, no encodings. States are sets of true
ground atoms and maps of defined object fluents (canonical names); derived predicates are
recomputed in every state, stratum by stratum, as least fixpoints; quantifiers range
over the typed objects; effects are evaluated in the state before the action and applied
together (deletions first, so an atom both deleted and added stays true).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from itertools import product

from tmkit.task.model import (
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
    FluentKey,
    Forall,
    ForallEffect,
    Formula,
    GroundAtom,
    Imply,
    Not,
    Obj,
    Or,
    Param,
    Problem,
    Term,
    Truth,
    TypeSpec,
    Var,
    When,
)

Binding = Mapping[str, str]


@dataclass(frozen=True)
class LiftedState:
    atoms: frozenset[GroundAtom]
    values: tuple[tuple[FluentKey, str], ...]  # sorted, defined fluents only

    def value_map(self) -> dict[FluentKey, str]:
        return dict(self.values)


class Interpreter:
    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.domain = problem.domain
        self._by_type: dict[TypeSpec, tuple[str, ...]] = {}
        self.strata = _strata(problem)

    def objects_of(self, types: TypeSpec) -> tuple[str, ...]:
        if types not in self._by_type:
            self._by_type[types] = self.problem.objects_of(types)
        return self._by_type[types]

    def initial_state(self) -> LiftedState:
        return LiftedState(self.problem.init_atoms, tuple(sorted(self.problem.init_values.items())))

    # --- evaluation -----------------------------------------------------------------------
    def closure(self, state: LiftedState) -> tuple[frozenset[GroundAtom], dict[FluentKey, str]]:
        """The state's atoms with every derived atom added, and its fluent values."""
        atoms = set(state.atoms)
        values = state.value_map()
        for stratum in self.strata:
            changed = True
            while changed:
                changed = False
                for rule in stratum:
                    for combo in product(*(self.objects_of(p.types) for p in rule.params)):
                        head = (rule.predicate, *combo)
                        if head in atoms:
                            continue
                        binding = dict(zip((p.name for p in rule.params), combo, strict=True))
                        if self.holds(rule.body, binding, atoms, values):
                            atoms.add(head)
                            changed = True
        return frozenset(atoms), values

    def term(self, term: Term, binding: Binding, values: Mapping[FluentKey, str]) -> str | None:
        if isinstance(term, Var):
            return binding[term.name]
        if isinstance(term, Obj):
            return term.name
        args = self.terms(term.args, binding, values)
        return None if args is None else values.get((term.function, *args))

    def terms(
        self, terms: Sequence[Term], binding: Binding, values: Mapping[FluentKey, str]
    ) -> tuple[str, ...] | None:
        """The objects of ``terms``, or ``None`` if one of them is undefined."""
        out: list[str] = []
        for term in terms:
            value = self.term(term, binding, values)
            if value is None:
                return None
            out.append(value)
        return tuple(out)

    def holds(
        self,
        formula: Formula,
        binding: Binding,
        atoms: frozenset[GroundAtom] | set[GroundAtom],
        values: Mapping[FluentKey, str],
    ) -> bool:
        if isinstance(formula, Atom):
            args = self.terms(formula.args, binding, values)
            return args is not None and (formula.predicate, *args) in atoms
        if isinstance(formula, Eq):
            left = self.term(formula.left, binding, values)
            return left is not None and left == self.term(formula.right, binding, values)
        if isinstance(formula, Not):
            return not self.holds(formula.arg, binding, atoms, values)
        if isinstance(formula, And):
            return all(self.holds(a, binding, atoms, values) for a in formula.args)
        if isinstance(formula, Or):
            return any(self.holds(a, binding, atoms, values) for a in formula.args)
        if isinstance(formula, Imply):
            return not self.holds(formula.condition, binding, atoms, values) or self.holds(
                formula.consequence, binding, atoms, values
            )
        if isinstance(formula, (Exists, Forall)):
            tests = (
                self.holds(formula.body, b, atoms, values)
                for b in self.extend(formula.params, binding)
            )
            return any(tests) if isinstance(formula, Exists) else all(tests)
        if isinstance(formula, Truth):
            return formula.value
        raise TypeError(f"not a formula: {formula!r}")

    def extend(self, params: Sequence[Param], binding: Binding) -> Iterator[dict[str, str]]:
        for combo in product(*(self.objects_of(p.types) for p in params)):
            extended = dict(binding)
            extended.update(zip((p.name for p in params), combo, strict=True))
            yield extended

    # --- actions ------------------------------------------------------------------------
    def bind(self, action: Action, args: Sequence[str]) -> dict[str, str] | None:
        """The binding of ``action`` to canonical ``args``, or ``None`` if they do not fit."""
        if len(args) != len(action.params):
            return None
        for arg, param in zip(args, action.params, strict=True):
            declared = self.problem.objects.get(arg)
            if declared is None or not self.domain.types.matches(declared, param.types):
                return None
        return dict(zip((p.name for p in action.params), args, strict=True))

    def apply(self, action: Action, binding: Binding, state: LiftedState) -> LiftedState | str:
        """The state after the action, or why it is not applicable (the unmet part)."""
        atoms, values = self.closure(state)
        if not self.holds(action.precondition, binding, atoms, values):
            return "precondition"
        adds: set[GroundAtom] = set()
        dels: set[GroundAtom] = set()
        assigned: dict[FluentKey, str | None] = {}
        conflict = self._effects(action.effects, binding, atoms, values, adds, dels, assigned)
        if conflict:
            return conflict
        derived = self.domain.derived_predicates()
        base = {a for a in state.atoms if a[0] not in derived}
        new_atoms = frozenset((base - dels) | adds)
        new_values = dict(values)
        for key, value in assigned.items():
            if value is None:
                new_values.pop(key, None)
            else:
                new_values[key] = value
        return LiftedState(new_atoms, tuple(sorted(new_values.items())))

    def _effects(
        self,
        effects: Sequence[Effect],
        binding: Binding,
        atoms: frozenset[GroundAtom],
        values: Mapping[FluentKey, str],
        adds: set[GroundAtom],
        dels: set[GroundAtom],
        assigned: dict[FluentKey, str | None],
    ) -> str:
        for effect in effects:
            if isinstance(effect, (Add, Delete)):
                args = self.terms(effect.atom.args, binding, values)
                if args is None:
                    return f"{effect.atom.predicate}: an argument is undefined"
                (adds if isinstance(effect, Add) else dels).add((effect.atom.predicate, *args))
            elif isinstance(effect, Assign):
                key_args = self.terms(effect.target.args, binding, values)
                if key_args is None:
                    return f"{effect.target.function}: an argument is undefined"
                key = (effect.target.function, *key_args)
                value = None if effect.value is None else self.term(effect.value, binding, values)
                if key in assigned and assigned[key] != value:
                    return f"conflicting assignments to ({' '.join(key)})"
                assigned[key] = value
            elif isinstance(effect, When):
                if self.holds(effect.condition, binding, atoms, values):
                    problem = self._effects(
                        effect.effects, binding, atoms, values, adds, dels, assigned
                    )
                    if problem:
                        return problem
            elif isinstance(effect, ForallEffect):
                for extended in self.extend(effect.params, binding):
                    problem = self._effects(
                        effect.effects, extended, atoms, values, adds, dels, assigned
                    )
                    if problem:
                        return problem
        return ""

    def goal_holds(self, state: LiftedState) -> bool:
        atoms, values = self.closure(state)
        return self.holds(self.problem.goal, {}, atoms, values)


def _strata(problem: Problem) -> list[list[DerivedRule]]:
    """Derived rules grouped into strata: each group after the groups it depends on
    (groups are the strongly connected components of the predicate dependencies)."""
    rules = problem.domain.derived
    derived = problem.domain.derived_predicates()
    depends: dict[str, set[str]] = {p: set() for p in sorted(derived)}
    for rule in rules:
        depends[rule.predicate] |= _predicates_in(rule.body) & derived
    reach = {p: _reach(p, depends) for p in depends}
    components: list[frozenset[str]] = []
    for name in depends:
        if not any(name in c for c in components):
            components.append(frozenset({name} | {o for o in reach[name] if name in reach[o]}))
    ordered: list[frozenset[str]] = []
    while len(ordered) < len(components):
        for component in components:
            if component in ordered:
                continue
            needs = {d for p in component for d in depends[p]} - component
            if all(any(d in done for done in ordered) for d in needs):
                ordered.append(component)
    return [[r for r in rules if r.predicate in component] for component in ordered]


def _predicates_in(formula: Formula) -> set[str]:
    if isinstance(formula, Atom):
        return {formula.predicate}
    if isinstance(formula, Not):
        return _predicates_in(formula.arg)
    if isinstance(formula, Imply):
        return _predicates_in(formula.condition) | _predicates_in(formula.consequence)
    if isinstance(formula, (And, Or)):
        return {p for a in formula.args for p in _predicates_in(a)}
    if isinstance(formula, (Exists, Forall)):
        return _predicates_in(formula.body)
    return set()


def _reach(start: str, depends: dict[str, set[str]]) -> set[str]:
    seen: set[str] = set()
    stack = [start]
    while stack:
        node = stack.pop()
        for nxt in depends.get(node, ()):
            if nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    return seen
