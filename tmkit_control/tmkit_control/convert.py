"""Conversions between the control core (``tmkit.control``) and ROS messages.

Goals in: a ``tmkit_interfaces/TaskMotionPlan`` → :class:`~tmkit.control.plan_input.PlanSpec`,
a ``trajectory_msgs/JointTrajectory`` → :class:`~tmkit.control.trajectory.TrajectorySpec`
(a trajectory whose points all have time 0 counts as untimed), control_msgs tolerances →
per-joint arrays (0 → the server's default, −1 → no limit). State out: ControllerState,
LoopStatistics, and points for feedback.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from builtin_interfaces.msg import Duration, Time
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tmkit.control.errors import GoalRejectedError
from tmkit.control.plan_input import PlanSpec, ReparentSpec, SegmentSpec, StepSpec, describe
from tmkit.control.statistics import LoopSummary
from tmkit.control.trajectory import TrajectorySpec, trajectory_spec
from tmkit.plan.errors import PlanError
from tmkit.plan.model import AllowedContacts
from tmkit_interfaces.msg import LoopStatistics as LoopStatisticsMsg
from tmkit_interfaces.msg import PlanSegment, TaskMotionPlan

FloatArray = npt.NDArray[np.float64]


def seconds(duration: Duration) -> float:
    return float(duration.sec) + float(duration.nanosec) * 1e-9


def trajectory_of(
    msg: JointTrajectory, what: str, *, require_times: bool = False
) -> TrajectorySpec:
    """The spec of a JointTrajectory. Velocities (accelerations) count only when every
    point has them; all times 0 means untimed (unless ``require_times``)."""
    points = list(msg.points)
    names = list(msg.joint_names)
    if not points:
        raise GoalRejectedError(f"{what} has no points", expected="at least one point")
    times = [seconds(p.time_from_start) for p in points]
    untimed = all(t == 0.0 for t in times) and not require_times
    velocities = _field(points, "velocities", len(names), what)
    accelerations = _field(points, "accelerations", len(names), what)
    if accelerations is not None and velocities is None:
        raise GoalRejectedError(f"{what} has accelerations but no velocities in some point")
    return trajectory_spec(
        names,
        [list(p.positions) for p in points],
        times=None if untimed else times,
        velocities=velocities,
        accelerations=accelerations,
        what=what,
    )


def _field(
    points: Sequence[JointTrajectoryPoint], name: str, k: int, what: str
) -> list[list[float]] | None:
    rows = [list(getattr(p, name)) for p in points]
    if all(len(r) == 0 for r in rows):
        return None
    for i, row in enumerate(rows):
        if len(row) != k:
            raise GoalRejectedError(
                f"{what}: point {i} has {len(row)} {name} for {k} joints",
                expected=f"{k} {name} in every point, or none in any",
            )
    return rows


def plan_of(msg: TaskMotionPlan) -> PlanSpec:
    """The spec of a TaskMotionPlan message."""
    steps = []
    for i, step in enumerate(msg.steps):
        segments: list[SegmentSpec] = []
        for j, segment in enumerate(step.segments):
            what = describe(i, step.action, j)
            if segment.kind == PlanSegment.MOTION:
                segments.append(trajectory_of(segment.trajectory, what))
            elif segment.kind == PlanSegment.REPARENT:
                if not segment.frame:
                    raise GoalRejectedError(f"{what}: a reparent names no frame")
                segments.append(ReparentSpec(segment.frame, segment.new_parent))
            elif segment.kind == PlanSegment.CONTACTS:
                segments.append(contacts_of(segment, what))
            else:
                raise GoalRejectedError(
                    f"{what}: unknown segment kind {segment.kind}",
                    expected="MOTION (0), REPARENT (1) or CONTACTS (2)",
                )
        steps.append(StepSpec(step.action, tuple(segments)))
    return PlanSpec(tuple(msg.variables), np.array(msg.start, dtype=np.float64), tuple(steps))


def contacts_of(segment: PlanSegment, what: str) -> AllowedContacts:
    """The change of allowed contacts of a CONTACTS segment."""
    try:
        return AllowedContacts(
            tuple((str(c.frame_a), str(c.frame_b)) for c in segment.allow_contacts),
            tuple((str(c.frame_a), str(c.frame_b)) for c in segment.end_contacts),
        )
    except PlanError as error:
        raise GoalRejectedError(f"{what}: {error.message}") from None


def tolerances_of(
    names: Sequence[str], entries: Sequence[object], default: float, what: str
) -> FloatArray:
    """Per-joint position tolerances of control_msgs/JointTolerance entries for
    ``names``: 0 → ``default``, −1 (any negative) → no limit (inf)."""
    values = np.full(len(names), default)
    index = {n: i for i, n in enumerate(names)}
    for entry in entries:
        name = str(entry.name)  # type: ignore[attr-defined]
        value = float(entry.position)  # type: ignore[attr-defined]
        if name not in index:
            raise GoalRejectedError(
                f"{what} names joint '{name}', which is not in the trajectory",
                expected=f"one of: {', '.join(names)}",
            )
        if math.isnan(value):
            raise GoalRejectedError(f"{what} of joint '{name}' is not a number")
        if value < 0.0:
            values[index[name]] = math.inf
        elif value > 0.0:
            values[index[name]] = value
    return values


def point_msg(positions: FloatArray, velocities: FloatArray | None = None) -> JointTrajectoryPoint:
    point = JointTrajectoryPoint()
    point.positions = [float(x) for x in positions]
    if velocities is not None:
        point.velocities = [float(x) for x in velocities]
    return point


def statistics_msg(summary: LoopSummary, stamp: Time, scheduling: str) -> LoopStatisticsMsg:
    return LoopStatisticsMsg(
        header=Header(stamp=stamp),
        window=summary.window,
        target_period=summary.target_period,
        rate=summary.rate,
        period_mean=summary.period_mean,
        period_p50=summary.period_p50,
        period_p99=summary.period_p99,
        period_max=summary.period_max,
        exec_p99=summary.exec_p99,
        qp_p50=summary.qp_p50,
        qp_p99=summary.qp_p99,
        cycles=summary.cycles,
        overruns=summary.overruns,
        total_cycles=summary.total_cycles,
        total_overruns=summary.total_overruns,
        scheduling=scheduling,
    )
