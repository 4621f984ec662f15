"""Grounding: reachable actions and derived atoms as a simplified :class:`GroundTask`.

Runs after :func:`tmkit.task.reachability.reachable`. Facts are classified once: atoms
of static predicates, and atoms or fluents that no reachable effect changes, are
constants folded into the formulas (static-fact elimination); the rest become the
task's indexed fluents. Quantifiers are expanded over the typed objects, function
terms are expanded into cases over the values their fluents can take, and every
formula is simplified; actions whose precondition becomes false, or that change
nothing, are pruned. Derived atoms whose definition folds to a constant disappear,
and the rest are ordered into strata (strongly connected components).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import product

from tmkit.task.ground_model import (
    GFALSE,
    GTRUE,
    UNDEFINED,
    GAnd,
    GAtom,
    GConst,
    GCopy,
    GDerived,
    GEffect,
    GFormula,
    GNot,
    GOr,
    GroundAction,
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
from tmkit.task.normalize import NormalTask, NormEffect, nnf, normalize
from tmkit.task.reachability import Binding, Reached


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


def g_and(parts: Iterable[GFormula]) -> GFormula:
    flat: list[GFormula] = []
    for part in parts:
        if isinstance(part, GConst):
            if not part.value:
                return GFALSE
            continue
        flat.extend(part.args if isinstance(part, GAnd) else (part,))
    flat = list(dict.fromkeys(flat))
    if not flat:
        return GTRUE
    return flat[0] if len(flat) == 1 else GAnd(tuple(flat))


def g_or(parts: Iterable[GFormula]) -> GFormula:
    flat: list[GFormula] = []
    for part in parts:
        if isinstance(part, GConst):
            if part.value:
                return GTRUE
            continue
        flat.extend(part.args if isinstance(part, GOr) else (part,))
    flat = list(dict.fromkeys(flat))
    if not flat:
        return GFALSE
    return flat[0] if len(flat) == 1 else GOr(tuple(flat))


def g_not(formula: GFormula) -> GFormula:
    """The negation of a ground literal or constant (the grounder keeps NNF)."""
    if isinstance(formula, GConst):
        return GConst(not formula.value)
    if isinstance(formula, GNot):
        return formula.arg
    if isinstance(formula, GAnd):
        return g_or(g_not(a) for a in formula.args)
    if isinstance(formula, GOr):
        return g_and(g_not(a) for a in formula.args)
    return GNot(formula)


class _Grounder:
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
    def classify(cls, task: NormalTask, reached: Reached) -> _Grounder:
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
    def of_task(cls, task: GroundTask) -> _Grounder:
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


def _components(bodies: Sequence[GFormula]) -> list[tuple[int, ...]]:
    """Strongly connected components of the derived-atom dependency graph, dependencies first."""
    edges = [sorted(_derived_refs(body)) for body in bodies]
    index_of: dict[int, int] = {}
    low: dict[int, int] = {}
    stack: list[int] = []
    on_stack: set[int] = set()
    result: list[tuple[int, ...]] = []
    counter = 0
    for root in range(len(bodies)):
        if root in index_of:
            continue
        work: list[tuple[int, int]] = [(root, 0)]
        while work:
            node, child = work.pop()
            if child == 0:
                index_of[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            if child < len(edges[node]):
                work.append((node, child + 1))
                target = edges[node][child]
                if target not in index_of:
                    work.append((target, 0))
                elif target in on_stack:
                    low[node] = min(low[node], index_of[target])
                continue
            for target in edges[node]:
                if target in on_stack:
                    low[node] = min(low[node], low[target])
            if low[node] == index_of[node]:
                component: list[int] = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                result.append(tuple(sorted(component)))
    return result


def _derived_refs(formula: GFormula) -> set[int]:
    if isinstance(formula, GDerived):
        return {formula.index}
    if isinstance(formula, GNot):
        return _derived_refs(formula.arg)
    if isinstance(formula, (GAnd, GOr)):
        return {r for a in formula.args for r in _derived_refs(a)}
    return set()


def _reads_state(formula: GFormula) -> bool:
    if isinstance(formula, (GAtom, GValue, GSame)):
        return True
    if isinstance(formula, GNot):
        return _reads_state(formula.arg)
    if isinstance(formula, (GAnd, GOr)):
        return any(_reads_state(a) for a in formula.args)
    return False


def _static_holds(formula: GFormula, true: set[int]) -> bool:
    if isinstance(formula, GDerived):
        return formula.index in true
    if isinstance(formula, GNot):
        return not _static_holds(formula.arg, true)
    if isinstance(formula, GAnd):
        return all(_static_holds(a, true) for a in formula.args)
    if isinstance(formula, GOr):
        return any(_static_holds(a, true) for a in formula.args)
    if isinstance(formula, GConst):
        return formula.value
    raise TypeError(f"not a static formula: {formula!r}")


def substitute(formula: GFormula, constants: dict[int, bool], renumber: dict[int, int]) -> GFormula:
    """Replace derived atoms by constants or new indices, simplifying on the way."""
    if isinstance(formula, GDerived):
        if formula.index in constants:
            return GConst(constants[formula.index])
        return GDerived(renumber[formula.index])
    if isinstance(formula, GNot):
        return g_not(substitute(formula.arg, constants, renumber))
    if isinstance(formula, GAnd):
        return g_and(substitute(a, constants, renumber) for a in formula.args)
    if isinstance(formula, GOr):
        return g_or(substitute(a, constants, renumber) for a in formula.args)
    return formula


def ground(task: NormalTask, reached: Reached) -> tuple[GroundTask, GroundingCounts]:
    grounder = _Grounder.classify(task, reached)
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
    for component in _components(bodies):
        for index in component:
            bodies[index] = substitute(bodies[index], constants, identity)
        if all(not _reads_state(bodies[i]) for i in component):
            # defined by constants and each other only: its least fixpoint is static
            true: set[int] = set()
            changed = True
            while changed:
                changed = False
                for index in component:
                    if index not in true and _static_holds(bodies[index], true):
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
    return _Grounder.of_task(task).formula(nnf(formula), {})
