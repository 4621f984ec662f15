"""Ground formulas: building them simplified, and the questions asked about them.

:func:`g_and`, :func:`g_or` and :func:`g_not` build formulas in negation normal form with
constants folded; :func:`substitute` replaces derived atoms by constants or new
indices; :func:`derived_refs` and :func:`state_refs` say what a formula reads;
:func:`components` orders derived atoms into strata (strongly connected components of
their dependencies, dependencies first).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from tmkit.task.ground_model import (
    GFALSE,
    GTRUE,
    GAnd,
    GAtom,
    GConst,
    GDerived,
    GFormula,
    GNot,
    GOr,
    GSame,
    GValue,
)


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


def components(bodies: Sequence[GFormula]) -> list[tuple[int, ...]]:
    """Strongly connected components of the derived-atom dependency graph, dependencies first."""
    edges = [sorted(derived_refs(body)) for body in bodies]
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


def derived_refs(formula: GFormula) -> set[int]:
    if isinstance(formula, GDerived):
        return {formula.index}
    if isinstance(formula, GNot):
        return derived_refs(formula.arg)
    if isinstance(formula, (GAnd, GOr)):
        return {r for a in formula.args for r in derived_refs(a)}
    return set()


def reads_state(formula: GFormula) -> bool:
    if isinstance(formula, (GAtom, GValue, GSame)):
        return True
    if isinstance(formula, GNot):
        return reads_state(formula.arg)
    if isinstance(formula, (GAnd, GOr)):
        return any(reads_state(a) for a in formula.args)
    return False


def static_holds(formula: GFormula, true: set[int]) -> bool:
    if isinstance(formula, GDerived):
        return formula.index in true
    if isinstance(formula, GNot):
        return not static_holds(formula.arg, true)
    if isinstance(formula, GAnd):
        return all(static_holds(a, true) for a in formula.args)
    if isinstance(formula, GOr):
        return any(static_holds(a, true) for a in formula.args)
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


def state_refs(formula: GFormula) -> set[tuple[str, int]]:
    """The basic fluents a formula reads directly: ``("p", i)`` and ``("f", i)``."""
    if isinstance(formula, GAtom):
        return {("p", formula.index)}
    if isinstance(formula, GValue):
        return {("f", formula.fluent)}
    if isinstance(formula, GSame):
        return {("f", formula.left), ("f", formula.right)}
    if isinstance(formula, GNot):
        return state_refs(formula.arg)
    if isinstance(formula, (GAnd, GOr)):
        return {r for a in formula.args for r in state_refs(a)}
    return set()
