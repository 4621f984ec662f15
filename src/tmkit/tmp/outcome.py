"""What a task–motion planning run returns.

:class:`Outcome` values match the result codes of ``tmkit_interfaces/action/Plan``
(the node maps them one to one). A :class:`TmpResult` carries the verified plan on
``SUCCESS``; in every case the statistics, a message saying what happened, and the task
problem when it was computed (its PDDL text is the task facts).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from tmkit.plan.model import TaskMotionPlan
from tmkit.task.model import Problem
from tmkit.task.plans import Plan
from tmkit.tmp.statistics import TmpStatistics


class Outcome(enum.Enum):
    SUCCESS = "success"
    INVALID_START = "invalid start"
    UNREACHABLE_GOAL = "unreachable goal"
    NO_PLAN_WITHIN_STEPS = "no plan within steps"
    TIMED_OUT = "timed out"
    CANCELED = "canceled"

    @property
    def found(self) -> bool:
        return self is Outcome.SUCCESS


@dataclass(frozen=True)
class TmpResult:
    """The outcome of a run; ``plan`` and ``task_plan`` are set on ``SUCCESS``.

    ``message`` explains a failure (with the last refinement failures seen);
    ``problem`` is the task problem computed from the scenes (``None`` if the run
    stopped before); ``failures`` lists the last refinement failures, newest last.
    """

    outcome: Outcome
    message: str
    statistics: TmpStatistics
    plan: TaskMotionPlan | None = None
    task_plan: Plan | None = None
    problem: Problem | None = None
    failures: tuple[str, ...] = field(default=())

    @property
    def found(self) -> bool:
        return self.outcome.found
