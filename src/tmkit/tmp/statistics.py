"""Statistics of a task–motion planning run.

:class:`TmpStatistics` is the value a run reports (the planner node sends it as a
``PlanStatistics`` message; ``tmkit plan`` prints it). :class:`Counters` is the mutable
tally one run keeps while it runs (owned by that run, never shared). Times in s,
memory in bytes.
"""

from __future__ import annotations

import resource
import sys
from dataclasses import asdict, dataclass, field

from tmkit.task.pipeline import Statistics


@dataclass(frozen=True)
class TmpStatistics:
    """What a run did.

    ``task_time``: in the task planner (grounding excluded: that is the ``ground``
    stage); ``motion_time``: refining operators (motion planning and the semantics'
    own work); ``verify_time``: verifying plans. ``task_plans``: task plans produced;
    ``refinements_tried`` / ``refinements_failed``: operator refinements attempted and
    failed (each failure adds a constraint); ``cache_hits``: operators whose refinement
    was reused from the prefix cache; ``constraints``: constraints added;
    ``horizon``: of the returned plan (or the last one tried); ``ground_actions`` /
    ``ground_fluents``: the grounded task's size; ``stages``: the named, timed stages.
    """

    total_time: float = 0.0
    task_time: float = 0.0
    motion_time: float = 0.0
    verify_time: float = 0.0
    horizon: int = 0
    task_plans: int = 0
    refinements_tried: int = 0
    refinements_failed: int = 0
    cache_hits: int = 0
    constraints: int = 0
    verification_failures: int = 0
    ground_actions: int = 0
    ground_fluents: int = 0
    motion_timeout: float = 0.0
    peak_memory: int = 0
    stages: Statistics = field(default_factory=Statistics)

    def summary(self) -> str:
        """One line for a terminal."""
        return (
            f"{self.total_time:.2f} s (task {self.task_time:.2f} s, motion "
            f"{self.motion_time:.2f} s, verify {self.verify_time:.2f} s), horizon "
            f"{self.horizon}, {self.task_plans} task plan(s), {self.refinements_tried} "
            f"refinement(s) ({self.refinements_failed} failed, {self.cache_hits} cached), "
            f"{self.constraints} constraint(s)"
        )


@dataclass
class Counters:
    """The running tally of one run (see :class:`TmpStatistics` for the fields)."""

    task_time: float = 0.0
    motion_time: float = 0.0
    verify_time: float = 0.0
    horizon: int = 0
    task_plans: int = 0
    refinements_tried: int = 0
    refinements_failed: int = 0
    cache_hits: int = 0
    constraints: int = 0
    verification_failures: int = 0
    ground_actions: int = 0
    ground_fluents: int = 0
    motion_timeout: float = 0.0

    def freeze(self, total_time: float, stages: Statistics) -> TmpStatistics:
        """The run's statistics: this tally (field by field) and what only the end knows."""
        return TmpStatistics(
            total_time=total_time, peak_memory=peak_memory(), stages=stages, **asdict(self)
        )


def peak_memory() -> int:
    """Peak resident memory of this process, bytes (``ru_maxrss``: KiB on Linux)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)
