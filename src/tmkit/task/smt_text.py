"""SMT-LIB text of ground formulas: names of variables at a point of the encoding, and
formulas over them, with constants folded.

A :class:`View` names each fluent at one point (a state, or the point just before an
action inside a parallel step); :class:`Renderer` writes ground formulas over a view,
object fluents as bit-vectors holding object indices. :func:`action_effects` gathers
an action's effects per fluent, the shape the encodings need.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from tmkit.task.ground_formulas import g_or
from tmkit.task.ground_model import (
    UNDEFINED,
    GAnd,
    GAtom,
    GConst,
    GCopy,
    GDerived,
    GFormula,
    GNot,
    GOr,
    GroundAction,
    GroundTask,
    GSame,
    GValue,
    ValueExpr,
)

Names = Callable[[int], str]


@dataclass(frozen=True)
class View:
    """How to name each fluent at one point of the encoding."""

    atom: Names
    fluent: Names
    derived: Names


def state_view(step: str) -> View:
    return View(lambda i: f"p{i}_{step}", lambda i: f"f{i}_{step}", lambda k: f"d{k}_{step}")


class Renderer:
    """Ground formulas as SMT-LIB text over the bit-vector codes of one task."""

    def __init__(self, task: GroundTask) -> None:
        self.undefined_code = len(task.objects)
        self.width = max(1, self.undefined_code.bit_length())
        self.sort = f"(_ BitVec {self.width})"
        self.domains = task.domains

    def code(self, value: int) -> str:
        code = self.undefined_code if value == UNDEFINED else value
        return f"#b{code:0{self.width}b}"

    def value(self, expr: ValueExpr, view: View) -> str:
        return view.fluent(expr.fluent) if isinstance(expr, GCopy) else self.code(expr)

    def formula(self, formula: GFormula, view: View) -> str:
        if isinstance(formula, GAtom):
            return view.atom(formula.index)
        if isinstance(formula, GValue):
            return f"(= {view.fluent(formula.fluent)} {self.code(formula.value)})"
        if isinstance(formula, GSame):
            same = f"(= {view.fluent(formula.left)} {view.fluent(formula.right)})"
            if UNDEFINED in self.domains[formula.left]:
                return f"(and {same} (not (= {view.fluent(formula.left)} {self.code(UNDEFINED)})))"
            return same
        if isinstance(formula, GDerived):
            return view.derived(formula.index)
        if isinstance(formula, GNot):
            return f"(not {self.formula(formula.arg, view)})"
        if isinstance(formula, GAnd):
            return "(and " + " ".join(self.formula(a, view) for a in formula.args) + ")"
        if isinstance(formula, GOr):
            return "(or " + " ".join(self.formula(a, view) for a in formula.args) + ")"
        if isinstance(formula, GConst):
            return "true" if formula.value else "false"
        raise TypeError(f"not a ground formula: {formula!r}")


def conj(parts: Sequence[str]) -> str:
    parts = [p for p in parts if p != "true"]
    if "false" in parts:
        return "false"
    if not parts:
        return "true"
    return parts[0] if len(parts) == 1 else "(and " + " ".join(parts) + ")"


def disj(parts: Sequence[str]) -> str:
    parts = [p for p in parts if p != "false"]
    if "true" in parts:
        return "true"
    if not parts:
        return "false"
    return parts[0] if len(parts) == 1 else "(or " + " ".join(parts) + ")"


def neg(text: str) -> str:
    if text == "true":
        return "false"
    if text == "false":
        return "true"
    return f"(not {text})"


@dataclass(frozen=True)
class ActionEffects:
    """An action's effects per fluent: the condition under which it adds / deletes each
    boolean fluent, and the (condition, value) pairs it assigns each object fluent."""

    adds: dict[int, GFormula]
    dels: dict[int, GFormula]
    assigns: dict[int, list[tuple[GFormula, ValueExpr]]]


def action_effects(action: GroundAction) -> ActionEffects:
    adds: dict[int, list[GFormula]] = {}
    dels: dict[int, list[GFormula]] = {}
    assigns: dict[int, list[tuple[GFormula, ValueExpr]]] = {}
    for effect in action.effects:
        for index in effect.adds:
            adds.setdefault(index, []).append(effect.condition)
        for index in effect.dels:
            dels.setdefault(index, []).append(effect.condition)
        for fluent, value in effect.assigns:
            assigns.setdefault(fluent, []).append((effect.condition, value))
    return ActionEffects(
        {i: g_or(c) for i, c in adds.items()},
        {i: g_or(c) for i, c in dels.items()},
        assigns,
    )
