"""Relaxed reachability: which ground actions, facts and fluent values can ever occur.

A delete-relaxed fixpoint over the lifted task, in the manner of Fast Downward's
translator (which does it in Datalog): starting from the initial state, an action
binding is *reachable* when its precondition can hold given the facts reached so far,
reading negative literals on changing facts as satisfiable and literals on static
facts exactly; its effects then add facts, fluent values and (recorded for the
grounder) deletions. Derived rules take part like actions. Bindings are enumerated by
joining the positive atoms and fluent equalities of each precondition against the
reached facts, so unreachable combinations are never built.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product

from tmkit.task.model import (
    ROOT_TYPE,
    And,
    Atom,
    Eq,
    Exists,
    Forall,
    Formula,
    FTerm,
    GroundAtom,
    Not,
    Obj,
    Or,
    Param,
    Term,
    Truth,
    TypeSpec,
    Var,
)
from tmkit.task.normalize import NormalTask, NormEffect, conjuncts

Binding = dict[str, str]
FluentKey = tuple[str, ...]


@dataclass
class Reached:
    """The result: reached facts and values, and reachable bindings per schema."""

    atoms: set[GroundAtom] = field(default_factory=set)
    values: dict[FluentKey, set[str | None]] = field(default_factory=dict)
    added: set[GroundAtom] = field(default_factory=set)
    deleted: set[GroundAtom] = field(default_factory=set)
    assigned: dict[FluentKey, set[str | None]] = field(default_factory=dict)
    action_bindings: list[list[tuple[str, ...]]] = field(default_factory=list)
    rule_bindings: list[list[tuple[str, ...]]] = field(default_factory=list)
    rounds: int = 0
    candidates: int = 0


class _Analysis:
    """The fixpoint's working state (one per call of :func:`reachable`)."""

    def __init__(self, task: NormalTask) -> None:
        problem = task.problem
        self.task = task
        self.hierarchy = problem.domain.types
        self.objects = tuple(problem.objects)
        self.object_types = problem.objects
        self._by_type: dict[TypeSpec, tuple[str, ...]] = {}
        self.static_predicates = task.static_predicates
        self.static_functions = task.static_functions
        self.init_atoms = problem.init_atoms
        self.init_values: Mapping[FluentKey, str] = problem.init_values
        self.out = Reached()
        self.by_predicate: dict[str, list[tuple[str, ...]]] = {}
        self.by_function: dict[str, list[tuple[tuple[str, ...], str]]] = {}
        self.changed: set[str] = set()
        for atom in sorted(problem.init_atoms):
            self._reach_atom(atom)
        for key, value in problem.init_values.items():
            self._reach_value(key, value)

    # --- objects and types -----------------------------------------------------
    def objects_of(self, types: TypeSpec) -> tuple[str, ...]:
        found = self._by_type.get(types)
        if found is None:
            if types == (ROOT_TYPE,):
                found = self.objects
            else:
                found = tuple(
                    o for o in self.objects if self.hierarchy.matches(self.object_types[o], types)
                )
            self._by_type[types] = found
        return found

    # --- reached facts ---------------------------------------------------------
    def _reach_atom(self, atom: GroundAtom) -> None:
        if atom not in self.out.atoms:
            self.out.atoms.add(atom)
            self.by_predicate.setdefault(atom[0], []).append(atom[1:])
            self.changed.add(atom[0])

    def _reach_value(self, key: FluentKey, value: str | None) -> None:
        values = self.out.values.setdefault(key, set())
        if value not in values:
            values.add(value)
            if value is not None:
                self.by_function.setdefault(key[0], []).append((key[1:], value))
            self.changed.add(key[0])

    def fluent_values(self, key: FluentKey) -> set[str | None]:
        if key[0] in self.static_functions:
            return {self.init_values.get(key)}
        return self.out.values.get(key, {None})

    # --- relaxed truth ---------------------------------------------------------
    def term_values(self, term: Term, binding: Binding) -> set[str | None]:
        if isinstance(term, Var):
            return {binding[term.name]}
        if isinstance(term, Obj):
            return {term.name}
        result: set[str | None] = set()
        for args in product(*(self.term_values(a, binding) for a in term.args)):
            if None in args:
                result.add(None)
                continue
            result |= self.fluent_values((term.function, *args))  # type: ignore[arg-type]
        return result

    def _static_term(self, term: Term) -> bool:
        if isinstance(term, FTerm):
            return term.function in self.static_functions and all(
                self._static_term(a) for a in term.args
            )
        return True

    def holds(self, formula: Formula, binding: Binding) -> bool:
        """Whether ``formula`` may hold in some reachable state (relaxed)."""
        if isinstance(formula, Atom):
            return self._atom_reached(formula, binding)
        if isinstance(formula, Eq):
            left = self.term_values(formula.left, binding)
            right = self.term_values(formula.right, binding)
            return any(v is not None and v in right for v in left)
        if isinstance(formula, Not):
            return self._negation_may_hold(formula.arg, binding)
        if isinstance(formula, And):
            return all(self.holds(a, binding) for a in formula.args)
        if isinstance(formula, Or):
            return any(self.holds(a, binding) for a in formula.args)
        if isinstance(formula, (Exists, Forall)):
            combos = self._extensions(formula.params, binding)
            test = (self.holds(formula.body, b) for b in combos)
            return any(test) if isinstance(formula, Exists) else all(test)
        if isinstance(formula, Truth):
            return formula.value
        raise TypeError(f"not a formula: {formula!r}")

    def _atom_reached(self, atom: Atom, binding: Binding) -> bool:
        static = atom.predicate in self.static_predicates
        facts = self.init_atoms if static else self.out.atoms
        for args in product(*(self.term_values(a, binding) for a in atom.args)):
            if None not in args and (atom.predicate, *args) in facts:
                return True
        return False

    def _negation_may_hold(self, formula: Formula, binding: Binding) -> bool:
        if isinstance(formula, Atom):
            if atom_is_static(formula, self.static_predicates, self.static_functions):
                return not self._atom_reached(formula, binding)
            return True
        if isinstance(formula, Eq):
            if self._static_term(formula.left) and self._static_term(formula.right):
                left = self.term_values(formula.left, binding)
                right = self.term_values(formula.right, binding)
                return not any(v is not None and v in right for v in left)
            return True
        return True  # only literals are negated in NNF

    def _extensions(self, params: Sequence[Param], binding: Binding) -> Iterator[Binding]:
        domains = [self.objects_of(p.types) for p in params]
        for combo in product(*domains):
            extended = dict(binding)
            extended.update(zip((p.name for p in params), combo, strict=True))
            yield extended

    # --- bindings by joins -----------------------------------------------------
    def bindings(self, params: Sequence[Param], precondition: Formula) -> Iterator[Binding]:
        allowed = {p.name: set(self.objects_of(p.types)) for p in params}
        core = [c for c in conjuncts(precondition) if _joinable(c)]
        partial: list[Binding] = [{}]
        bound: set[str] = set()
        remaining = list(core)
        while remaining and partial:
            remaining.sort(key=lambda c: (-len(_variables(c) & bound), self._size(c)))
            literal = remaining.pop(0)
            partial = [b for start in partial for b in self._match(literal, start, allowed)]
            bound |= _variables(literal)
        free = [p for p in params if p.name not in bound]
        for start in partial:
            if not free:
                yield start
                continue
            for combo in product(*(sorted(allowed[p.name]) for p in free)):
                extended = dict(start)
                extended.update(zip((p.name for p in free), combo, strict=True))
                yield extended

    def _size(self, literal: Formula) -> int:
        if isinstance(literal, Atom):
            return len(self._atom_facts(literal.predicate))
        return len(self.by_function.get(_fterm(literal).function, ())) + 1

    def _atom_facts(self, predicate: str) -> Sequence[tuple[str, ...]]:
        return self.by_predicate.get(predicate, ())

    def _match(
        self, literal: Formula, start: Binding, allowed: dict[str, set[str]]
    ) -> Iterator[Binding]:
        if isinstance(literal, Atom):
            candidates: Iterable[tuple[str, ...]] = self._atom_facts(literal.predicate)
            pattern: Sequence[Term] = literal.args
        else:
            term = _fterm(literal)
            other = literal.right if literal.left is term else literal.left  # type: ignore[union-attr]
            pattern = (*term.args, other)
            candidates = ((*args, value) for args, value in self._function_facts(term.function))
        for fact in candidates:
            binding = _unify(pattern, fact, start, allowed)
            if binding is not None:
                yield binding

    def _function_facts(self, function: str) -> Iterable[tuple[tuple[str, ...], str]]:
        if function in self.static_functions:
            return (
                (key[1:], value) for key, value in self.init_values.items() if key[0] == function
            )
        return self.by_function.get(function, ())

    # --- effects -----------------------------------------------------------------
    def apply(self, effects: Sequence[NormEffect], binding: Binding) -> bool:
        """Relaxed effects of a reached binding; ``True`` if the binding must be revisited:
        some effect still waits for its condition, or assigns a value read from a fluent
        (whose reached values may still grow)."""
        waiting = False
        for effect in effects:
            combos = self._extensions(effect.params, binding) if effect.params else iter((binding,))
            for full in combos:
                if not self.holds(effect.condition, full):
                    waiting = True
                    continue
                if effect.atom is not None:
                    atom = ground_atom(effect.atom, full)
                    if effect.kind == "add":
                        self.out.added.add(atom)
                        self._reach_atom(atom)
                    else:
                        self.out.deleted.add(atom)
                elif effect.target is not None:
                    key = (effect.target.function, *(_arg(a, full) for a in effect.target.args))
                    values = (
                        {None} if effect.value is None else self.term_values(effect.value, full)
                    )
                    for value in values:
                        self.out.assigned.setdefault(key, set()).add(value)
                        self._reach_value(key, value)
                    if isinstance(effect.value, FTerm):
                        waiting = True
        return waiting


def atom_is_static(
    atom: Atom, static_predicates: frozenset[str], static_functions: frozenset[str]
) -> bool:
    def static_term(term: Term) -> bool:
        if isinstance(term, FTerm):
            return term.function in static_functions and all(static_term(a) for a in term.args)
        return True

    return atom.predicate in static_predicates and all(static_term(a) for a in atom.args)


def _joinable(literal: Formula) -> bool:
    if isinstance(literal, Atom):
        return all(isinstance(a, (Var, Obj)) for a in literal.args)
    if isinstance(literal, Eq):
        sides = (literal.left, literal.right)
        terms = [s for s in sides if isinstance(s, FTerm)]
        plain = [s for s in sides if isinstance(s, (Var, Obj))]
        return (
            len(terms) == 1
            and len(plain) == 1
            and all(isinstance(a, (Var, Obj)) for a in terms[0].args)
        )
    return False


def _fterm(literal: Formula) -> FTerm:
    if isinstance(literal, Eq):
        if isinstance(literal.left, FTerm):
            return literal.left
        if isinstance(literal.right, FTerm):
            return literal.right
    raise TypeError(f"not a fluent equality: {literal!r}")


def _variables(literal: Formula) -> set[str]:
    terms: Sequence[Term] = ()
    if isinstance(literal, Atom):
        terms = literal.args
    elif isinstance(literal, Eq):
        term = _fterm(literal)
        terms = (*term.args, literal.right if literal.left is term else literal.left)
    return {t.name for t in terms if isinstance(t, Var)}


def _unify(
    pattern: Sequence[Term], fact: Sequence[str], start: Binding, allowed: dict[str, set[str]]
) -> Binding | None:
    binding = start
    copied = False
    for term, value in zip(pattern, fact, strict=True):
        if isinstance(term, Obj):
            if term.name != value:
                return None
            continue
        if not isinstance(term, Var):
            return None
        current = binding.get(term.name)
        if current is not None:
            if current != value:
                return None
            continue
        if term.name in allowed and value not in allowed[term.name]:
            return None
        if not copied:
            binding = dict(binding)
            copied = True
        binding[term.name] = value
    return binding


def _arg(term: Term, binding: Binding) -> str:
    if isinstance(term, Var):
        return binding[term.name]
    if isinstance(term, Obj):
        return term.name
    raise TypeError("function terms are not allowed as effect arguments")


def ground_atom(atom: Atom, binding: Binding) -> GroundAtom:
    return (atom.predicate, *(_arg(a, binding) for a in atom.args))


def _symbols(formula: Formula) -> set[str]:
    if isinstance(formula, Atom):
        return {formula.predicate} | {s for a in formula.args for s in _term_symbols(a)}
    if isinstance(formula, Eq):
        return _term_symbols(formula.left) | _term_symbols(formula.right)
    if isinstance(formula, Not):
        return _symbols(formula.arg)
    if isinstance(formula, (And, Or)):
        return {s for a in formula.args for s in _symbols(a)}
    if isinstance(formula, (Exists, Forall)):
        return _symbols(formula.body)
    return set()


def _term_symbols(term: Term) -> set[str]:
    if isinstance(term, FTerm):
        return {term.function} | {s for a in term.args for s in _term_symbols(a)}
    return set()


def reachable(task: NormalTask) -> Reached:
    """Run the relaxed fixpoint; bindings are returned sorted by object order."""
    analysis = _Analysis(task)
    out = analysis.out
    schemas: list[tuple[tuple[Param, ...], Formula, Sequence[NormEffect], GroundAtom | None]] = []
    for action in task.actions:
        schemas.append((action.params, action.precondition, action.effects, None))
    for rule in task.rules:
        schemas.append((rule.params, rule.body, (), (rule.predicate,)))
    reads = [
        _symbols(pre)
        | {s for e in effects for s in _symbols(e.condition)}
        | {s for e in effects if e.value is not None for s in _term_symbols(e.value)}
        for _, pre, effects, _ in schemas
    ]
    found: list[dict[tuple[str, ...], Binding]] = [{} for _ in schemas]
    waiting: list[dict[tuple[str, ...], Binding]] = [{} for _ in schemas]
    first = True
    while first or analysis.changed:
        out.rounds += 1
        changed, analysis.changed = analysis.changed, set()
        for index, (params, pre, effects, head) in enumerate(schemas):
            if not first and not (reads[index] & changed):
                continue
            for key, binding in list(waiting[index].items()):
                if not analysis.apply(effects, binding):
                    del waiting[index][key]
            for binding in analysis.bindings(params, pre):
                key = tuple(binding[p.name] for p in params)
                if key in found[index]:
                    continue
                out.candidates += 1
                if not analysis.holds(pre, binding):
                    continue
                found[index][key] = binding
                if head is not None:
                    analysis._reach_atom((head[0], *key))
                elif analysis.apply(effects, binding):
                    waiting[index][key] = binding
        first = False
    order = {name: i for i, name in enumerate(analysis.objects)}
    sorted_keys = [sorted(f, key=lambda k: [order[o] for o in k]) for f in found]
    out.action_bindings = sorted_keys[: len(task.actions)]
    out.rule_bindings = sorted_keys[len(task.actions) :]
    return out
