"""The constraint the loop adds when an operator fails to refine.

``INFORMED`` (default): :func:`~tmkit.task.forbid_step`, the operator in the complete task
state before it. ``PLAN``: :func:`~tmkit.task.forbid_plan`, the whole plan (the naive
baseline of the original's self-comparison). ``COLLISION``: the operator where the
partial state holds that the semantics' collision function computes from the frames
seen in collision (:func:`~tmkit.task.forbid_in_state`). A partial state that does not
hold where the operator failed would not exclude the failed plan: the loop then falls
back to ``INFORMED``, as it does when the semantics have no collision function or it
declines (returns ``None``).

Every motion-failure constraint is added with scope ``HORIZON`` (see
:mod:`tmkit.task.constraints` and docs/completeness.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from tmkit.scene.graph import SceneGraph
from tmkit.semantics.errors import RefinementError, SemanticsError
from tmkit.semantics.registry import DomainSemantics, OperatorCall
from tmkit.task.constraints import (
    AtomLiteral,
    Constraint,
    ForbidOperator,
    Literal,
    forbid_in_state,
    forbid_plan,
    forbid_step,
)
from tmkit.task.errors import TaskError
from tmkit.task.model import Problem
from tmkit.task.plans import AbstractState, Plan
from tmkit.tmp.options import ConstraintMode


@dataclass(frozen=True)
class ChosenConstraint:
    """The constraint to add and what it forbids, in words."""

    constraint: Constraint
    description: str
    mode: ConstraintMode


def literal_holds(literal: Literal, state: AbstractState, problem: Problem) -> bool:
    """Whether ``literal`` (canonical names) holds in ``state`` (its static facts read
    from the problem's initial state)."""
    if isinstance(literal, AtomLiteral):
        atom = literal.atom
        changing = {tuple(a.lower() for a in t) for t in state.true_atoms | state.false_atoms}
        truth = state.holds(atom) if atom in changing else atom in problem.init_atoms
        return truth == literal.value
    keys = {tuple(a.lower() for a in k) for k in state.values}
    value = state.value(literal.fluent) if literal.fluent in keys else None
    if literal.fluent not in keys:
        value = problem.init_values.get(literal.fluent)
    same = (value.lower() if value is not None else None) == literal.value
    return same == literal.equal


def failure_constraint(
    mode: ConstraintMode,
    problem: Problem,
    semantics: DomainSemantics,
    plan: Plan,
    index: int,
    failure: RefinementError,
    scene: SceneGraph,
) -> ChosenConstraint:
    """The constraint for the failure of operator ``index`` of ``plan`` (refined from
    ``scene``), by ``mode``."""
    step = plan.steps[index]
    if mode is ConstraintMode.PLAN:
        return ChosenConstraint(forbid_plan(plan), "the whole task plan", mode)
    if mode is ConstraintMode.COLLISION and semantics.has_collision_constraint:
        call = OperatorCall(step.operator.name, step.operator.args)
        facts = semantics.collision_constraint(scene, call, failure.frame_names())
        if facts is not None:
            try:
                chosen: ForbidOperator = forbid_in_state(problem, step.operator, facts)
            except TaskError as error:
                raise SemanticsError(
                    f"{semantics.origin}: collision_constraint gave invalid facts for "
                    f"{step.operator}: {error.message}",
                    expected=error.expected,
                ) from None
            if all(literal_holds(lit, step.state, problem) for lit in chosen.state):
                where = f"where {len(facts)} fact(s) hold" if facts else "in every state"
                return ChosenConstraint(chosen, f"{step.operator} {where}", mode)
    return ChosenConstraint(
        forbid_step(plan, index), f"{step.operator} in its state", ConstraintMode.INFORMED
    )
