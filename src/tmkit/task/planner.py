"""The task-planner interface: one protocol, several methods behind it.

A :class:`TaskPlanner` starts a :class:`PlanningSession` for a problem. A session yields a
stream of plans: :meth:`~PlanningSession.next_plan` returns the next plan that honours
every constraint added so far (a :class:`~tmkit.task.plans.PlanResult`, never an
exception for the normal "no plan" outcomes), :meth:`~PlanningSession.add_constraint`
adds a constraint for the current horizon or for good, and
:meth:`~PlanningSession.cancel` stops a running request from another thread.

How the task–motion loop uses it (the seed's algorithm): take a plan; refine its
operators in order; when operator ``k`` fails in motion, add
``forbid_step(plan, k)`` with :attr:`~tmkit.task.constraints.Scope.HORIZON` and ask for
the next plan. See :mod:`tmkit.task.constraints` for why the scope is the horizon.

Planners: ``"smt"`` (:mod:`tmkit.task.smt_planner`, incremental z3) and
``"fast-downward"`` (:mod:`tmkit.task.fd_planner`, forward search with the Fast Downward
binary on a compiled PDDL task).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from tmkit.errors import one_of
from tmkit.task.constraints import Constraint, Scope
from tmkit.task.errors import TaskError
from tmkit.task.ground_model import GroundTask
from tmkit.task.model import Problem
from tmkit.task.pipeline import Statistics
from tmkit.task.plans import PlanResult

PLANNERS = ("smt", "fast-downward")


@dataclass(frozen=True)
class PlannerOptions:
    """Options of a planning session.

    ``max_steps``: the largest horizon (SMT: steps; Fast Downward: plan length) tried.
    ``time_budget``: wall time for one :meth:`PlanningSession.next_plan` call, s (``None``:
    unlimited). ``encoding``: the SMT encoding, ``"parallel"`` or ``"sequential"``.
    ``search``: the Fast Downward configuration, an alias (``"lama-first"``) or a
    ``--search`` string (``"astar(lmcut())"``). ``seed``: the solver's random seed.
    """

    max_steps: int = 64
    time_budget: float | None = None
    encoding: str = "parallel"
    search: str = "lama-first"
    seed: int = 0


class PlanningSession(Protocol):
    """A stream of plans for one problem, steered by constraints."""

    @property
    def task(self) -> GroundTask:
        """The ground task the session plans for."""
        ...

    @property
    def horizon(self) -> int:
        """The horizon being searched (the length bound of the plans returned next)."""
        ...

    @property
    def statistics(self) -> Statistics:
        """Stages run so far (ground, encode, search, ...) with their counts."""
        ...

    def next_plan(self, time_budget: float | None = None) -> PlanResult:
        """The next plan honouring every constraint (``time_budget`` overrides the option).

        If no constraint was added since the previous plan, that plan is forbidden
        first (permanently), so that consecutive calls enumerate distinct plans.
        """
        ...

    def add_constraint(self, constraint: Constraint, scope: Scope = Scope.HORIZON) -> None:
        """Honour ``constraint`` in later plans: for the current horizon, or for good."""
        ...

    def cancel(self) -> None:
        """Stop the running (or next) request: it returns ``CANCELED`` within 100 ms,
        and so does every later one. Safe to call from any thread."""
        ...

    def close(self) -> None:
        """Release the solver or child processes."""
        ...


class TaskPlanner(Protocol):
    name: str

    def start(self, problem: Problem, options: PlannerOptions) -> PlanningSession:
        """Ground ``problem`` and return a session ready for :meth:`next_plan`."""
        ...


def planner_named(name: str) -> TaskPlanner:
    """The planner called ``name`` (``"smt"`` or ``"fast-downward"``)."""
    if name == "smt":
        from tmkit.task.smt_planner import SmtPlanner

        return SmtPlanner()
    if name in ("fast-downward", "fd"):
        from tmkit.task.fd_planner import FastDownwardPlanner

        return FastDownwardPlanner()
    raise TaskError(f"unknown task planner '{name}'", expected=one_of(PLANNERS))
