"""The plan validator: applies a plan to the initial state with PDDL semantics.

Independent of the planners: it runs on :mod:`tmkit.task.interpreter`, which reads only
the parsed model. :func:`validate` reports the first step that cannot be applied (with
the unmet parts of its precondition, or the conflicting effect) and, for a plan that
applies, the goal conditions left unmet.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from tmkit.task.interpreter import Interpreter, LiftedState
from tmkit.task.model import (
    And,
    Atom,
    Eq,
    Exists,
    Forall,
    Formula,
    FTerm,
    Imply,
    Not,
    Obj,
    Or,
    Problem,
    Term,
    Var,
)
from tmkit.task.plans import Operator, Plan
from tmkit.task.writer import format_formula


@dataclass(frozen=True)
class ValidationReport:
    """``valid`` plans apply step by step and reach the goal.

    Otherwise ``failed_step`` (0-based) and ``reason`` say where and why a step could not
    be applied (``unmet`` lists the unmet precondition parts in PDDL), or ``unmet_goals``
    lists the goal parts false at the end.
    """

    valid: bool
    steps: int
    failed_step: int | None = None
    failed_operator: Operator | None = None
    reason: str = ""
    unmet: tuple[str, ...] = ()
    unmet_goals: tuple[str, ...] = ()

    def message(self) -> str:
        if self.valid:
            return f"valid plan of {self.steps} steps"
        if self.failed_step is not None:
            detail = "; ".join(self.unmet) if self.unmet else self.reason
            return f"step {self.failed_step} ({self.failed_operator}) is not applicable: {detail}"
        return "the plan does not reach the goal: unmet " + "; ".join(self.unmet_goals)


def validate(problem: Problem, plan: Plan | Sequence[Operator]) -> ValidationReport:
    operators = plan.operators if isinstance(plan, Plan) else tuple(plan)
    interpreter = Interpreter(problem)
    state: LiftedState = interpreter.initial_state()
    spell = problem.spell
    for index, operator in enumerate(operators):
        key = operator.key
        action = problem.domain.action(key[0])
        if action is None:
            return ValidationReport(
                False, index, index, operator, f"unknown action '{operator.name}'"
            )
        binding = interpreter.bind(action, key[1:])
        if binding is None:
            return ValidationReport(
                False, index, index, operator, "wrong arguments (number, unknown objects or types)"
            )
        after = interpreter.apply(action, binding, state)
        if isinstance(after, str):
            unmet: tuple[str, ...] = ()
            if after == "precondition":
                atoms, values = interpreter.closure(state)
                parts = (
                    action.precondition.args
                    if isinstance(action.precondition, And)
                    else (action.precondition,)
                )
                unmet = tuple(
                    format_formula(substitute(p, binding), spell)
                    for p in parts
                    if not interpreter.holds(p, binding, atoms, values)
                )
            return ValidationReport(False, index, index, operator, after, unmet)
        state = after
    atoms, values = interpreter.closure(state)
    goal = problem.goal
    parts = goal.args if isinstance(goal, And) else (goal,)
    unmet_goals = tuple(
        format_formula(p, spell) for p in parts if not interpreter.holds(p, {}, atoms, values)
    )
    return ValidationReport(not unmet_goals, len(operators), unmet_goals=unmet_goals)


def substitute_term(term: Term, binding: Mapping[str, str]) -> Term:
    if isinstance(term, Var):
        return Obj(binding[term.name]) if term.name in binding else term
    if isinstance(term, FTerm):
        return FTerm(term.function, tuple(substitute_term(a, binding) for a in term.args))
    return term


def substitute(formula: Formula, binding: Mapping[str, str]) -> Formula:
    """``formula`` with the variables of ``binding`` replaced by its objects."""
    if isinstance(formula, Atom):
        return Atom(formula.predicate, tuple(substitute_term(a, binding) for a in formula.args))
    if isinstance(formula, Eq):
        return Eq(substitute_term(formula.left, binding), substitute_term(formula.right, binding))
    if isinstance(formula, Not):
        return Not(substitute(formula.arg, binding))
    if isinstance(formula, And):
        return And(tuple(substitute(a, binding) for a in formula.args))
    if isinstance(formula, Or):
        return Or(tuple(substitute(a, binding) for a in formula.args))
    if isinstance(formula, Imply):
        return Imply(
            substitute(formula.condition, binding), substitute(formula.consequence, binding)
        )
    if isinstance(formula, (Exists, Forall)):
        inner = {k: v for k, v in binding.items() if k not in {p.name for p in formula.params}}
        body = substitute(formula.body, inner)
        return (
            Exists(formula.params, body)
            if isinstance(formula, Exists)
            else Forall(formula.params, body)
        )
    return formula
