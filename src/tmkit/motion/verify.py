"""Independent verification of motions: joint limits, and collisions re-checked at 1 cm.

This check does not use OMPL or the planner's motion validator. A motion segment is a
polyline in joint space (the time parametrization keeps the robot on it). Each straight
piece is walked with an adaptive step chosen by forward kinematics (Pinocchio): between
two consecutive checks, the origin of every frame with collision geometry that the
segment moves — the end effector, a grasped object, every link of the arm — moves at
most ``resolution`` (default 1 cm, as a straight chord; a step that moves more is made
shorter and tried again), and no joint moves more than
:data:`~tmkit.motion.sweep.MAX_JOINT_STEP`; each state is checked for collision by the
scene layer's checker. Every waypoint is checked against the joint limits, and
consecutive segments of a plan must join.

The report names the first failure in execution order: the segment, the piece (from
waypoint ``i`` to ``i + 1``), the fraction along it, and the time from the segment's
start when the segment is timed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.motion.models import ModelCache
from tmkit.motion.sweep import Sweep, quintic_time
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent, TaskMotionPlan
from tmkit.scene.config import Configuration
from tmkit.scene.errors import SceneError
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]

#: Largest travel (m) of any moved frame's origin between two checks.
VERIFY_RESOLUTION = 0.01
#: Waypoints may exceed limits by this much (rounding), rad or m.
LIMIT_TOLERANCE = 1e-9
#: A segment must start within this (rad or m) of where the previous one ended.
JOIN_TOLERANCE = 1e-6


@dataclass(frozen=True)
class VerificationFailure:
    """The first failing point: ``segment`` index, ``waypoint`` (the piece from it to the
    next), ``fraction`` along the piece, ``time`` (s from the segment start; ``None`` if
    untimed), ``reason`` (``collision``, ``joint limits``, ``unknown variable``,
    ``discontinuity``, ``reparent``), a human-readable ``detail``, and the colliding
    frame pairs. For a reparent that cannot be made, ``segment`` is the number of motion
    segments before it."""

    segment: int
    waypoint: int
    fraction: float
    time: float | None
    reason: str
    detail: str
    colliding_frames: tuple[tuple[str, str], ...] = ()

    def describe(self) -> str:
        when = f" at t = {self.time:.3f} s" if self.time is not None else ""
        return (
            f"segment {self.segment}, waypoint {self.waypoint} + {self.fraction:.3f}{when}: "
            f"{self.reason}: {self.detail}"
        )


@dataclass(frozen=True)
class VerificationReport:
    """The outcome: ``failure`` is ``None`` when every segment passed. ``checks``
    collision checks were made; ``largest_step`` (m) is the largest travel of a moved
    frame between two consecutive checks."""

    segments: int
    checks: int
    largest_step: float
    failure: VerificationFailure | None = None

    @property
    def ok(self) -> bool:
        return self.failure is None


def verify_segment(
    scene: SceneGraph,
    config: Configuration,
    segment: MotionSegment,
    *,
    resolution: float = VERIFY_RESOLUTION,
    models: ModelCache | None = None,
    index: int = 0,
) -> VerificationReport:
    """Verify one motion segment of ``scene``: variables not in the segment stay at their
    values in ``config``; the segment need not start at ``config``."""
    cache = models if models is not None else ModelCache(capacity=2)
    sweep_or_failure = _prepare(scene, config, segment, cache, resolution, index)
    if isinstance(sweep_or_failure, VerificationFailure):
        return VerificationReport(1, 0, 0.0, sweep_or_failure)
    sweep, full = sweep_or_failure
    failure = _walk(sweep, segment, full, index)
    return VerificationReport(1, sweep.checks, sweep.largest, failure)


def _prepare(
    scene: SceneGraph,
    config: Configuration,
    segment: MotionSegment,
    cache: ModelCache,
    resolution: float,
    index: int,
) -> tuple[Sweep, FloatArray] | VerificationFailure:
    table = scene.variables
    unknown = [name for name in segment.variables if name not in table]
    if unknown:
        return VerificationFailure(
            index, 0, 0.0, None, "unknown variable", f"'{unknown[0]}' is not a scene variable"
        )
    columns = table.indices(segment.variables)
    lower, upper = table.lower[columns], table.upper[columns]
    for i, q in enumerate(segment.waypoints):
        outside = np.nonzero((q < lower - LIMIT_TOLERANCE) | (q > upper + LIMIT_TOLERANCE))[0]
        if outside.size:
            j = int(outside[0])
            time = float(segment.times[i]) if segment.times is not None else None
            return VerificationFailure(
                index,
                i,
                0.0,
                time,
                "joint limits",
                f"{segment.variables[j]} = {q[j]:.6g} is outside [{lower[j]:.6g}, {upper[j]:.6g}]",
            )
    full = np.repeat(config.vector[None, :], len(segment.waypoints), axis=0)
    full[:, columns] = segment.waypoints
    return Sweep(cache.models(scene), segment.variables, resolution), full


def _walk(
    sweep: Sweep, segment: MotionSegment, full: FloatArray, index: int
) -> VerificationFailure | None:
    times = segment.times
    checker = sweep.models.checker
    if sweep.collides(full[0]):
        return VerificationFailure(
            index,
            0,
            0.0,
            0.0 if times is not None else None,
            "collision",
            "the first waypoint is in collision",
            checker.colliding_pairs(full[0]),
        )
    for i in range(len(full) - 1):
        hit = sweep.first_collision(full[i], full[i + 1])
        if hit is None:
            continue
        fraction, q = hit
        time = (
            quintic_time(fraction, float(times[i]), float(times[i + 1]))
            if times is not None
            else None
        )
        pairs = checker.colliding_pairs(q)
        named = ", ".join(f"{a}–{b}" for a, b in pairs[:4]) or "contact"
        return VerificationFailure(index, i, fraction, time, "collision", named, pairs)
    return None


def verify_segments(
    items: Iterable[tuple[SceneGraph, Configuration, MotionSegment]],
    *,
    resolution: float = VERIFY_RESOLUTION,
    models: ModelCache | None = None,
) -> VerificationReport:
    """Verify segments in order (each in its own scene and base configuration); the
    report names the first failure."""
    cache = models if models is not None else ModelCache(capacity=4)
    checks, largest, count = 0, 0.0, 0
    for i, (scene, config, segment) in enumerate(items):
        report = verify_segment(
            scene, config, segment, resolution=resolution, models=cache, index=i
        )
        checks, largest, count = checks + report.checks, max(largest, report.largest_step), i + 1
        if report.failure is not None:
            return VerificationReport(count, checks, largest, report.failure)
    return VerificationReport(count, checks, largest)


def verify_plan(
    scene: SceneGraph,
    plan: TaskMotionPlan,
    config: Configuration | None = None,
    *,
    resolution: float = VERIFY_RESOLUTION,
    models: ModelCache | None = None,
) -> VerificationReport:
    """Verify a whole plan from ``scene`` at ``config`` (default: the plan's start
    configuration over the scene's defaults): its motions in order, the scene changing at
    each reparent, each motion starting where the robot is. Segment indices in the report
    count the plan's motion segments from 0."""
    cache = models if models is not None else ModelCache(capacity=4)
    if config is None:
        config = scene.variables.default()
        if plan.start is not None:
            known = {k: v for k, v in plan.start.as_dict().items() if k in scene.variables}
            config = config.with_values(known)
    checks, largest, count = 0, 0.0, 0
    for step in plan.steps:
        for item in step.segments:
            if isinstance(item, Reparent):
                try:
                    scene = scene.reparent(item.frame, item.new_parent, config)
                except SceneError as error:
                    failure = VerificationFailure(
                        count,
                        0,
                        0.0,
                        None,
                        "reparent",
                        f"r {item.frame} {item.new_parent}: " + error.message,
                    )
                    return VerificationReport(count, checks, largest, failure)
                continue
            if isinstance(item, AllowedContacts):
                try:
                    scene = scene.with_allowed_collisions(item.applied_to(scene.allowed_collisions))
                except SceneError as error:
                    failure = VerificationFailure(
                        count, 0, 0.0, None, "contacts", "#@ allowed contacts: " + error.message
                    )
                    return VerificationReport(count, checks, largest, failure)
                continue
            columns = scene.variables.indices([n for n in item.variables if n in scene.variables])
            if len(columns) == len(item.variables):
                gap = float(np.max(np.abs(config.vector[columns] - item.start)))
                if gap > JOIN_TOLERANCE:
                    failure = VerificationFailure(
                        count,
                        0,
                        0.0,
                        0.0 if item.times is not None else None,
                        "discontinuity",
                        f"the motion starts {gap:.3g} away from where the robot is",
                    )
                    return VerificationReport(count + 1, checks, largest, failure)
            report = verify_segment(
                scene, config, item, resolution=resolution, models=cache, index=count
            )
            count += 1
            checks, largest = checks + report.checks, max(largest, report.largest_step)
            if report.failure is not None:
                return VerificationReport(count, checks, largest, report.failure)
            config = config.with_vector_at(columns, item.end)
    return VerificationReport(count, checks, largest)
