"""The task layer: PDDL, grounding, task planners that yield alternate plans, a validator.

The pipeline, in stages (each timed, with counts, in a
:class:`~tmkit.task.pipeline.Statistics`):

1. **parse** — :func:`load_problem` reads a domain and a problem file
   (:mod:`~tmkit.task.domain_parser`, :mod:`~tmkit.task.problem_parser`), or
   :func:`problem_from_facts` builds the problem from nested prefix lists computed by
   the domain semantics (:mod:`~tmkit.task.facts`).
2. **normalize** — negation normal form, flat effects, static symbols
   (:mod:`~tmkit.task.normalize`).
3. **ground** — relaxed reachability and static-fact elimination
   (:mod:`~tmkit.task.reachability`, :mod:`~tmkit.task.grounding`), giving a
   :class:`~tmkit.task.ground_model.GroundTask`.
4. **encode** and **search** — a :class:`~tmkit.task.planner.TaskPlanner`
   (:func:`planner_named`): ``"smt"`` (incremental z3, :mod:`~tmkit.task.smt_planner`)
   or ``"fast-downward"`` (:mod:`~tmkit.task.fd_planner`). A session returns plans one
   after another (:class:`~tmkit.task.plans.PlanResult`) under constraints
   (:mod:`~tmkit.task.constraints`).

:func:`validate` checks a plan on an independent code path (:mod:`~tmkit.task.validator`).
The planner modules import z3 or start processes; they are imported on demand by
:func:`planner_named`.
"""

from tmkit.task.constraints import (
    ForbidOperator,
    ForbidPlan,
    Occurrence,
    Scope,
    StateFormula,
    forbid_in_state,
    forbid_plan,
    forbid_step,
    operator_from_expr,
    state_formula,
)
from tmkit.task.errors import ConstraintError, FactError, PddlError, PlannerError, TaskError
from tmkit.task.facts import goal_from_text, problem_from_facts
from tmkit.task.model import Domain, Problem
from tmkit.task.pipeline import Statistics, ground_problem, load_problem
from tmkit.task.planner import PlannerOptions, PlanningSession, TaskPlanner, planner_named
from tmkit.task.plans import AbstractState, Operator, Plan, PlanResult, PlanStatus, PlanStep
from tmkit.task.validator import ValidationReport, validate

__all__ = [
    "AbstractState",
    "ConstraintError",
    "Domain",
    "FactError",
    "ForbidOperator",
    "ForbidPlan",
    "Occurrence",
    "Operator",
    "PddlError",
    "Plan",
    "PlanResult",
    "PlanStatus",
    "PlanStep",
    "PlannerError",
    "PlannerOptions",
    "PlanningSession",
    "Problem",
    "Scope",
    "StateFormula",
    "Statistics",
    "TaskError",
    "TaskPlanner",
    "ValidationReport",
    "forbid_in_state",
    "forbid_plan",
    "forbid_step",
    "goal_from_text",
    "ground_problem",
    "load_problem",
    "operator_from_expr",
    "planner_named",
    "problem_from_facts",
    "state_formula",
    "validate",
]
