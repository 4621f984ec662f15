"""Constraints on the plans a session returns, and the scope they live in.

* :class:`ForbidOperator`: this ground operator is not taken in any state that matches
  this partial state, at any step. With the complete state before a failed step
  (:func:`forbid_step`) it is the seed's default motion-failure constraint; with the
  partial state the domain semantics compute from colliding frames
  (:func:`forbid_in_state`) it is the collision constraint; with no state it forbids
  the operator everywhere.
* :class:`ForbidPlan`: this sequence of operators is not returned again.
* :class:`StateFormula`: a caller-supplied PDDL formula over states that must hold
  always, never, at the end, or at some point of the plan.

**Scope.** Each constraint is added with a :class:`Scope`. ``HORIZON`` constraints hold
while the planner searches the current horizon and are dropped when it grows;
``PERMANENT`` ones hold for the rest of the session. The task–motion loop adds its
motion-failure constraints (:func:`forbid_step`, :func:`forbid_in_state`) with
``HORIZON``, as the original TMKit did: a refinement that failed may succeed when it is
tried again (sampling-based motion planners are probabilistically complete, and the
operator may be reached in another geometric situation), so a failed operator must come
back once the horizon grows. A permanent motion-failure constraint would remove
operators for good on the evidence of one random trial, and the whole loop would lose
its probabilistic completeness. ``PERMANENT`` is for facts that do not depend on
sampling: operators known to be kinematically impossible, user restrictions
(:class:`StateFormula`), and plans already enumerated (``tmkit task --alternates``).

Constraints refer to operators and facts by name (case-insensitive); the ``*_from_*``
builders check names against the problem and raise :class:`FactError` or
:class:`ConstraintError` naming the offending expression.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from tmkit.errors import one_of
from tmkit.task.errors import ConstraintError, FactError
from tmkit.task.formula_parser import parse_formula, parse_term
from tmkit.task.model import Atom, Eq, Formula, FTerm, Not, Obj, Problem
from tmkit.task.plans import AbstractState, Operator, Plan
from tmkit.task.problem_parser import vocabulary
from tmkit.task.sexpr import (
    Node,
    PrefixExpr,
    SList,
    Symbol,
    from_prefix_list,
    node_error,
    read_sexprs,
)


class Scope(Enum):
    HORIZON = "horizon"
    PERMANENT = "permanent"


@dataclass(frozen=True)
class AtomLiteral:
    """A boolean fact (canonical names) and whether it is true."""

    atom: tuple[str, ...]
    value: bool = True


@dataclass(frozen=True)
class ValueLiteral:
    """An object fluent (canonical names) has ``value`` (``None``: undefined), or not."""

    fluent: tuple[str, ...]
    value: str | None
    equal: bool = True


Literal = AtomLiteral | ValueLiteral


@dataclass(frozen=True)
class ForbidOperator:
    operator: Operator
    state: tuple[Literal, ...] = ()


@dataclass(frozen=True)
class ForbidPlan:
    operators: tuple[Operator, ...]


class Occurrence(Enum):
    ALWAYS = "always"
    NEVER = "never"
    FINAL = "final"
    SOMETIME = "sometime"


@dataclass(frozen=True)
class StateFormula:
    """``formula`` (closed, over the problem's objects) must hold ``when``."""

    formula: Formula
    when: Occurrence = Occurrence.ALWAYS


Constraint = ForbidOperator | ForbidPlan | StateFormula


def state_literals(state: AbstractState) -> tuple[Literal, ...]:
    """The complete state as literals (canonical names)."""
    out: list[Literal] = [AtomLiteral(_lower(a), True) for a in sorted(state.true_atoms)]
    out += [AtomLiteral(_lower(a), False) for a in sorted(state.false_atoms)]
    out += [
        ValueLiteral(_lower(k), None if v is None else v.lower())
        for k, v in sorted(state.values.items(), key=lambda kv: kv[0])
    ]
    return tuple(out)


def _lower(names: Sequence[str]) -> tuple[str, ...]:
    return tuple(n.lower() for n in names)


def forbid_step(plan: Plan, index: int) -> ForbidOperator:
    """Forbid the operator of step ``index`` of ``plan`` in the complete state before it."""
    if not 0 <= index < len(plan.steps):
        raise ConstraintError(f"plan step {index} does not exist (the plan has {len(plan.steps)})")
    step = plan.steps[index]
    return ForbidOperator(step.operator, state_literals(step.state))


def forbid_plan(plan: Plan) -> ForbidPlan:
    return ForbidPlan(plan.operators)


def operator_from_expr(problem: Problem, expr: PrefixExpr | Operator) -> Operator:
    """An operator from ``["PICK-UP", "block_a", "loc"]`` (or an :class:`Operator`), checked
    against the problem's actions, their arity and the argument types."""
    parts = list(expr.expr()) if isinstance(expr, Operator) else expr
    if isinstance(parts, str) or not parts or not all(isinstance(p, str) for p in parts):
        raise ConstraintError(f"operator {expr!r}: expected [ACTION, ARG...] of names")
    name, *args = (str(p) for p in parts)
    domain = problem.domain
    action = domain.action(name.lower())
    if action is None:
        raise ConstraintError(
            f"operator {parts!r}: unknown action '{name}'",
            expected=one_of(domain.spell(a.name) for a in domain.actions),
        )
    if len(args) != len(action.params):
        raise ConstraintError(
            f"operator {parts!r}: '{name}' takes {len(action.params)} arguments, got {len(args)}"
        )
    for arg, param in zip(args, action.params, strict=True):
        declared = problem.objects.get(arg.lower())
        if declared is None:
            raise ConstraintError(
                f"operator {parts!r}: unknown object '{arg}'",
                expected=one_of(problem.spell(o) for o in problem.objects),
            )
        if not domain.types.matches(declared, param.types):
            raise ConstraintError(
                f"operator {parts!r}: '{arg}' is not of type "
                f"{' or '.join(param.types)} ({param.name})"
            )
    return Operator(domain.spell(action.name), tuple(problem.spell(a.lower()) for a in args))


def literals_from_exprs(
    problem: Problem, exprs: Sequence[PrefixExpr], origin: str = "state"
) -> tuple[Literal, ...]:
    """Partial-state literals from prefix lists: ``["ON", "a", "b"]``, ``["NOT", [...]]``,
    ``["=", ["POSITION", "a"], "loc"]`` (``"undefined"`` allowed as the value)."""
    vocab = vocabulary(problem.domain, problem.objects)
    if isinstance(exprs, str) or not isinstance(exprs, Sequence):
        raise FactError(f"{origin}: {exprs!r} is not a list of facts")
    out: list[Literal] = []
    for index, expr in enumerate(exprs):
        node = from_prefix_list(expr, origin, f"{origin}[{index}]")
        negated = False
        if isinstance(node, SList) and node.head_key() == "not":
            if len(node.items) != 2:
                raise node_error(node, "expected ['NOT', FACT]")
            node, negated = node.items[1], True
        if (
            isinstance(node, SList)
            and node.head_key() == "="
            and len(node.items) == 3
            and isinstance(node.items[2], Symbol)
            and node.items[2].key == "undefined"
        ):
            target = parse_term(node.items[1], {}, vocab)
            if not isinstance(target, FTerm):
                raise node_error(
                    node.items[1],
                    "expected a function term",
                    expected="['=', [FUNCTION, OBJ...], VALUE]",
                )
            out.append(ValueLiteral(_fluent_key(target, node), None, not negated))
            continue
        out.append(_literal(parse_formula(node, {}, vocab), negated, node))
    return tuple(out)


def _fluent_key(term: FTerm, node: Node) -> tuple[str, ...]:
    args: list[str] = []
    for arg in term.args:
        if not isinstance(arg, Obj):
            raise node_error(node, "fluent arguments must be objects")
        args.append(arg.name)
    return (term.function, *args)


def _literal(formula: Formula, negated: bool, node: Node) -> Literal:
    if isinstance(formula, Not):
        return _literal(formula.arg, not negated, node)
    if isinstance(formula, Atom):
        args: list[str] = []
        for arg in formula.args:
            if not isinstance(arg, Obj):
                raise node_error(node, "the arguments of a fact must be objects")
            args.append(arg.name)
        return AtomLiteral((formula.predicate, *args), not negated)
    if isinstance(formula, Eq):
        left, right = formula.left, formula.right
        if isinstance(right, FTerm) and isinstance(left, Obj):
            left, right = right, left
        if isinstance(left, FTerm) and isinstance(right, Obj):
            return ValueLiteral(_fluent_key(left, node), right.name, not negated)
    raise node_error(
        node,
        "not a fact",
        expected="[PREDICATE, OBJ...], ['NOT', FACT] or ['=', [FUNCTION, OBJ...], OBJ]",
    )


def forbid_in_state(
    problem: Problem, operator: PrefixExpr | Operator, state: Sequence[PrefixExpr]
) -> ForbidOperator:
    """The collision constraint: ``operator`` is not taken where ``state`` (a partial state,
    e.g. from the semantics' collision function) holds."""
    return ForbidOperator(
        operator_from_expr(problem, operator), literals_from_exprs(problem, state)
    )


def state_formula(
    problem: Problem, formula: PrefixExpr | str, when: Occurrence = Occurrence.ALWAYS
) -> StateFormula:
    """A :class:`StateFormula` from a prefix list or PDDL text (``"(not (on a b))"``)."""
    vocab = vocabulary(problem.domain, problem.objects)
    if isinstance(formula, str):
        nodes = read_sexprs(formula, "formula")
        if len(nodes) != 1:
            raise FactError(f"formula {formula!r}: expected exactly one formula")
        node = nodes[0]
    else:
        node = from_prefix_list(formula, "formula", "formula")
    return StateFormula(parse_formula(node, {}, vocab), when)
