"""Grounding lifted formulas and effects, given what is known about every fact.

A :class:`Grounder` holds the classification of the facts of a problem: the changing
boolean fluents and object fluents (with their indices and the values each can take),
the derived atoms, and the constant truth of everything else (initial values of static
and never-changed facts). With it, lifted formulas with a variable binding become
simplified ground formulas: quantifiers are expanded over the typed objects, function
terms into cases over their fluents' values, constants folded.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from itertools import product

from tmkit.task.ground_formulas import (
    g_and,
    g_not,
    g_or,
)
from tmkit.task.ground_model import (
    GFALSE,
    GTRUE,
    UNDEFINED,
    GAtom,
    GConst,
    GCopy,
    GDerived,
    GEffect,
    GFormula,
    GroundTask,
    GSame,
    GValue,
    ValueExpr,
)
from tmkit.task.model import (
    ROOT_TYPE,
    And,
    Atom,
    Eq,
    Exists,
    FluentKey,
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
from tmkit.task.normalize import NormalTask, NormEffect, normalize
from tmkit.task.reachability import Binding, Reached


class Grounder:
    """Grounds lifted formulas and effects given the classification of every fact."""

    def __init__(
        self,
        task: NormalTask,
        atom_index: dict[GroundAtom, int],
        fluent_index: dict[FluentKey, int],
        domains: tuple[tuple[int, ...], ...],
        derived_index: dict[GroundAtom, int],
        derived_constants: dict[GroundAtom, bool] | None = None,
    ) -> None:
        problem = task.problem
        self.task = task
        self.hierarchy = problem.domain.types
        self.objects = tuple(problem.objects)
        self.code = {name: i for i, name in enumerate(self.objects)}
        self._by_type: dict[TypeSpec, tuple[str, ...]] = {}
        self.derived_predicates = problem.domain.derived_predicates()
        self.init_atoms = problem.init_atoms
        self.init_values = problem.init_values
        self.atom_index = atom_index
        self.fluent_index = fluent_index
        self.domains = domains
        self.derived_index = derived_index
        self.derived_constants = derived_constants or {}

    @classmethod
    def classify(cls, task: NormalTask, reached: Reached) -> Grounder:
        """Classify facts after relaxed reachability: changing atoms and fluents get
        indices, everything else keeps its initial value."""
        problem = task.problem
        init = problem.init_atoms
        derived = problem.domain.derived_predicates()
        changing = sorted(
            a
            for a in reached.atoms
            if a[0] not in derived
            and a[0] not in task.static_predicates
            and ((a in reached.added and a not in init) or (a in reached.deleted and a in init))
        )
        fluents: list[FluentKey] = []
        for key in sorted(reached.assigned):
            initial = problem.init_values.get(key)
            if key[0] not in task.static_functions and reached.assigned[key] - {initial}:
                fluents.append(key)
        code = {name: i for i, name in enumerate(problem.objects)}

        def code_of(value: str | None) -> int:
            return UNDEFINED if value is None else code[value]

        domains = tuple(
            tuple(
                sorted(code_of(v) for v in reached.assigned[key] | {problem.init_values.get(key)})
            )
            for key in fluents
        )
        derived_atoms = sorted(a for a in reached.atoms if a[0] in derived)
        return cls(
            task,
            {atom: i for i, atom in enumerate(changing)},
            {key: i for i, key in enumerate(fluents)},
            domains,
            {atom: i for i, atom in enumerate(derived_atoms)},
        )

    @classmethod
    def of_task(cls, task: GroundTask) -> Grounder:
        """The classification a ground task was built with (to ground new formulas)."""
        return cls(
            normalize(task.problem),
            {atom: i for i, atom in enumerate(task.atoms)},
            {key: i for i, key in enumerate(task.fluents)},
            task.domains,
            {atom: i for i, atom in enumerate(task.derived_atoms)},
            dict(task.derived_constants),
        )

    def _code(self, value: str | None) -> int:
        return UNDEFINED if value is None else self.code[value]

    def objects_of(self, types: TypeSpec) -> tuple[str, ...]:
        found = self._by_type.get(types)
        if found is None:
            problem = self.task.problem
            found = (
                self.objects
                if types == (ROOT_TYPE,)
                else tuple(
                    o for o in self.objects if self.hierarchy.matches(problem.objects[o], types)
                )
            )
            self._by_type[types] = found
        return found

    # --- terms: cases over fluent values -----------------------------------------
    def term_cases(self, term: Term, binding: Binding) -> list[tuple[GFormula, int | GCopy]]:
        """``(condition, value)`` pairs: the term has ``value`` (a code, or a fluent's
        value) exactly when ``condition`` holds."""
        if isinstance(term, Var):
            return [(GTRUE, self.code[binding[term.name]])]
        if isinstance(term, Obj):
            return [(GTRUE, self.code[term.name])]
        cases: list[tuple[GFormula, int | GCopy]] = []
        for combo in product(*(self._constant_cases(a, binding) for a in term.args)):
            condition = g_and(c for c, _ in combo)
            codes = [v for _, v in combo]
            if UNDEFINED in codes:
                cases.append((condition, UNDEFINED))
                continue
            key = (term.function, *(self.objects[c] for c in codes))
            index = self.fluent_index.get(key)
            if index is not None:
                cases.append((condition, GCopy(index)))
            else:
                cases.append((condition, self._code(self.init_values.get(key))))
        return cases

    def _constant_cases(self, term: Term, binding: Binding) -> list[tuple[GFormula, int]]:
        """Cases with constant codes: a fluent's value is split over its domain."""
        result: list[tuple[GFormula, int]] = []
        for condition, value in self.term_cases(term, binding):
            if isinstance(value, GCopy):
                for code in self.domains[value.fluent]:
                    test = GValue(value.fluent, code)
                    result.append((g_and((condition, test)), code))
            else:
                result.append((condition, value))
        return result

    # --- formulas -------------------------------------------------------------------
    def formula(self, formula: Formula, binding: Binding) -> GFormula:
        if isinstance(formula, Atom):
            return self.atom(formula, binding)
        if isinstance(formula, Eq):
            return self.equal(formula.left, formula.right, binding)
        if isinstance(formula, Not):
            return g_not(self.formula(formula.arg, binding))
        if isinstance(formula, And):
            return g_and(self.formula(a, binding) for a in formula.args)
        if isinstance(formula, Or):
            return g_or(self.formula(a, binding) for a in formula.args)
        if isinstance(formula, (Exists, Forall)):
            parts = (
                self.formula(formula.body, b) for b in self.extensions(formula.params, binding)
            )
            return g_or(parts) if isinstance(formula, Exists) else g_and(parts)
        if isinstance(formula, Truth):
            return GConst(formula.value)
        raise TypeError(f"not a formula: {formula!r}")

    def extensions(self, params: Sequence[Param], binding: Binding) -> Iterable[Binding]:
        for combo in product(*(self.objects_of(p.types) for p in params)):
            extended = dict(binding)
            extended.update(zip((p.name for p in params), combo, strict=True))
            yield extended

    def atom(self, atom: Atom, binding: Binding) -> GFormula:
        if all(isinstance(a, (Var, Obj)) for a in atom.args):
            return self.ground_atom_formula(
                (
                    atom.predicate,
                    *(
                        binding[a.name] if isinstance(a, Var) else a.name
                        for a in atom.args
                        if isinstance(a, (Var, Obj))
                    ),
                )
            )
        parts: list[GFormula] = []
        for combo in product(*(self._constant_cases(a, binding) for a in atom.args)):
            codes = [v for _, v in combo]
            if UNDEFINED in codes:
                continue
            ground = (atom.predicate, *(self.objects[c] for c in codes))
            parts.append(g_and([*(c for c, _ in combo), self.ground_atom_formula(ground)]))
        return g_or(parts)

    def ground_atom_formula(self, atom: GroundAtom) -> GFormula:
        if atom[0] in self.derived_predicates:
            index = self.derived_index.get(atom)
            if index is not None:
                return GDerived(index)
            return GConst(self.derived_constants.get(atom, False))
        index = self.atom_index.get(atom)
        if index is not None:
            return GAtom(index)
        # static, or no reachable effect changes it: it keeps its initial value
        return GConst(atom in self.init_atoms)

    def equal(self, left: Term, right: Term, binding: Binding) -> GFormula:
        parts: list[GFormula] = []
        for lc, lv in self.term_cases(left, binding):
            for rc, rv in self.term_cases(right, binding):
                parts.append(g_and((lc, rc, self._same(lv, rv))))
        return g_or(parts)

    def _same(self, left: int | GCopy, right: int | GCopy) -> GFormula:
        if isinstance(left, int) and isinstance(right, int):
            return GConst(left != UNDEFINED and left == right)
        if isinstance(left, int):
            left, right = right, left
        if isinstance(right, int):
            if not isinstance(left, GCopy):
                raise TypeError("unreachable")  # both ints handled above
            if right == UNDEFINED or right not in self.domains[left.fluent]:
                return GFALSE
            return GValue(left.fluent, right)
        if not isinstance(left, GCopy):
            raise TypeError("unreachable")
        if left.fluent == right.fluent:
            return (
                g_not(GValue(left.fluent, UNDEFINED))
                if UNDEFINED in self.domains[left.fluent]
                else GTRUE
            )
        common = set(self.domains[left.fluent]) & set(self.domains[right.fluent]) - {UNDEFINED}
        return GSame(left.fluent, right.fluent) if common else GFALSE

    # --- effects ----------------------------------------------------------------------
    def effects(self, effects: Sequence[NormEffect], binding: Binding) -> tuple[GEffect, ...]:
        grouped: dict[GFormula, tuple[list[int], list[int], list[tuple[int, ValueExpr]]]] = {}
        for effect in effects:
            combos = self.extensions(effect.params, binding) if effect.params else (binding,)
            for full in combos:
                condition = self.formula(effect.condition, full)
                if condition == GFALSE:
                    continue
                adds, dels, assigns = grouped.setdefault(condition, ([], [], []))
                if effect.atom is not None:
                    atom = (
                        effect.atom.predicate,
                        *(
                            full[a.name] if isinstance(a, Var) else a.name
                            for a in effect.atom.args
                            if isinstance(a, (Var, Obj))
                        ),
                    )
                    index = self.atom_index.get(atom)
                    if index is not None:
                        (adds if effect.kind == "add" else dels).append(index)
                elif effect.target is not None:
                    assigns.extend(self._assign(effect.target, effect.value, full))
        result: list[GEffect] = []
        for condition, (adds, dels, assigns) in grouped.items():
            add_set = tuple(dict.fromkeys(adds))
            del_set = tuple(d for d in dict.fromkeys(dels) if d not in add_set)
            assign_set = tuple(dict.fromkeys(assigns))
            if add_set or del_set or assign_set:
                result.append(GEffect(condition, add_set, del_set, assign_set))
        return tuple(result)

    def _assign(
        self, target: FTerm, value: Term | None, binding: Binding
    ) -> list[tuple[int, ValueExpr]]:
        key = (
            target.function,
            *(
                binding[a.name] if isinstance(a, Var) else a.name
                for a in target.args
                if isinstance(a, (Var, Obj))
            ),
        )
        index = self.fluent_index.get(key)
        if index is None:
            return []  # the fluent never changes: the assignment keeps its value
        if value is None:
            return [(index, UNDEFINED)]
        cases = self.term_cases(value, binding)
        if len(cases) != 1 or cases[0][0] != GTRUE:
            raise TypeError("nested function terms in assigned values are not supported")
        return [(index, cases[0][1])]
