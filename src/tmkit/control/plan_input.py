"""A task–motion plan as the controller receives it (from the Execute action or a plan
file): a start configuration and steps of motions, reparents and changes of the allowed
contacts (the plan layer's :class:`~tmkit.plan.model.AllowedContacts`).

These values only hold what was sent (shapes checked, nothing resolved);
:func:`tmkit.control.program.compile_plan` checks them against the controller and
the scene. :func:`plan_from_model` converts the plan layer's
:class:`~tmkit.plan.model.TaskMotionPlan` (a ``.tmp`` file) into one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.control.errors import GoalRejectedError
from tmkit.control.trajectory import TrajectorySpec, trajectory_spec
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent, TaskMotionPlan

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ReparentSpec:
    """Move ``frame`` under ``new_parent`` (empty: the global root), keeping its pose."""

    frame: str
    new_parent: str


SegmentSpec = TrajectorySpec | ReparentSpec | AllowedContacts


@dataclass(frozen=True)
class StepSpec:
    """One task action (its text; may be empty) and its segments, in order."""

    action: str
    segments: tuple[SegmentSpec, ...]


@dataclass(frozen=True, eq=False)
class PlanSpec:
    """``variables`` with their ``start`` values (may both be empty), and the steps."""

    variables: tuple[str, ...]
    start: FloatArray
    steps: tuple[StepSpec, ...]

    def __post_init__(self) -> None:
        start = np.array(self.start, dtype=np.float64).reshape(-1)
        if start.shape != (len(self.variables),):
            raise GoalRejectedError(
                f"the plan's start has {start.shape[0]} values for {len(self.variables)} variables"
            )
        if len(set(self.variables)) != len(self.variables):
            twice = sorted({v for v in self.variables if self.variables.count(v) > 1})
            raise GoalRejectedError(f"the plan's start names variable(s) twice: {', '.join(twice)}")
        if not np.all(np.isfinite(start)):
            name = self.variables[int(np.argmax(~np.isfinite(start)))]
            raise GoalRejectedError(f"the plan's start value of {name} is not finite")
        start.setflags(write=False)
        object.__setattr__(self, "start", start)

    @property
    def segment_count(self) -> int:
        return sum(len(step.segments) for step in self.steps)


def describe(step: int, action: str, segment: int) -> str:
    """How errors name a segment: ``step 2 (PICK-UP block_a), segment 1``."""
    named = f" ({action})" if action else ""
    return f"step {step}{named}, segment {segment}"


def plan_from_model(plan: TaskMotionPlan) -> PlanSpec:
    """The :class:`PlanSpec` of a plan-layer plan (its motions untimed unless timed)."""
    steps = []
    for i, step in enumerate(plan.steps):
        action = step.action or ""
        segments: list[SegmentSpec] = []
        for j, segment in enumerate(step.segments):
            if isinstance(segment, MotionSegment):
                segments.append(
                    trajectory_spec(
                        segment.variables,
                        segment.waypoints,
                        times=segment.times,
                        what=describe(i, action, j),
                    )
                )
            elif isinstance(segment, Reparent):
                segments.append(ReparentSpec(segment.frame, segment.new_parent))
            elif isinstance(segment, AllowedContacts):
                segments.append(segment)
        steps.append(StepSpec(action, tuple(segments)))
    start = plan.start
    return PlanSpec(
        variables=start.variables if start is not None else (),
        start=start.values if start is not None else np.zeros(0),
        steps=tuple(steps),
    )
