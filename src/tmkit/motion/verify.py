"""Independent verification of motions: joint limits, and collisions re-checked at 1 cm.

This check does not use OMPL or the planner's motion validator. A motion segment is a
polyline in joint space (the time parametrization keeps the robot on it). Each straight
piece is walked with an adaptive step chosen by forward kinematics (Pinocchio): between
two consecutive checks, the origin of every frame with collision geometry that the
segment moves — the end effector, a grasped object, every link of the arm — moves at
most ``resolution`` (default 1 cm, as a straight chord; a step that moves more is made
shorter and tried again), and no joint moves more than :data:`MAX_JOINT_STEP`; each
state is checked for collision by the scene layer's checker. Every waypoint is checked against
the joint limits, and consecutive segments of a plan must join.

The report names the first failure in execution order: the segment, the piece (from
waypoint ``i`` to ``i + 1``), the fraction along it, and the time from the segment's
start when the segment is timed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.motion.models import ModelCache, SceneModels
from tmkit.plan.model import MotionSegment, Reparent, TaskMotionPlan
from tmkit.scene.config import Configuration
from tmkit.scene.errors import SceneError
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]

#: Largest travel (m) of any moved frame's origin between two checks.
VERIFY_RESOLUTION = 0.01
#: Largest change (rad or m) of any joint between two checks.
MAX_JOINT_STEP = 0.05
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


def _quintic_time(fraction: float, t0: float, t1: float) -> float:
    """The time at which the rest-to-rest quintic scaling has covered ``fraction``."""
    low, high = 0.0, 1.0
    for _ in range(50):
        tau = (low + high) / 2.0
        if tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau) < fraction:
            low = tau
        else:
            high = tau
    return t0 + (low + high) / 2.0 * (t1 - t0)


class _Sweep:
    """Walks the pieces of one segment in one graph."""

    def __init__(self, models: SceneModels, variables: tuple[str, ...], resolution: float) -> None:
        import pinocchio as pin

        self.models = models
        self.resolution = resolution
        graph = models.graph
        moved: set[str] = set()
        wanted = set(variables)
        for frame in graph.frames():
            joint = frame.joint
            if frame.parent in moved or (joint is not None and joint.variable in wanted):
                moved.add(frame.name)
        kin = models.kinematics
        bodies = [n for n in graph.order if n in moved and graph[n].collision_geometry]
        self.frame_ids = [kin.frame_id(name) for name in bodies or sorted(moved)]
        self._fk = pin.framesForwardKinematics
        self.checks = 0
        self.largest = 0.0

    def points(self, q: FloatArray) -> FloatArray:
        kin = self.models.kinematics
        self._fk(kin.model, kin.data, kin.q_pin(q))
        placements = kin.data.oMf
        if not self.frame_ids:
            return np.zeros((0, 3))
        return np.array([placements[i].translation for i in self.frame_ids])

    def collides(self, q: FloatArray) -> bool:
        self.checks += 1
        return bool(self.models.checker.in_collision(q))

    def first_collision(self, q_a: FloatArray, q_b: FloatArray) -> tuple[float, FloatArray] | None:
        """The first colliding (fraction, configuration) after ``q_a`` up to ``q_b``."""
        delta = q_b - q_a
        largest_joint = float(np.max(np.abs(delta))) if delta.size else 0.0
        if largest_joint == 0.0:
            return None
        h_max = min(1.0, MAX_JOINT_STEP / largest_joint)
        s, h = 0.0, h_max
        P = self.points(q_a)
        while s < 1.0:
            h = min(h, 1.0 - s)
            while True:
                q = q_a + (s + h) * delta
                P_new = self.points(q)
                travel = float(np.max(np.linalg.norm(P_new - P, axis=1))) if len(P) else 0.0
                if travel <= self.resolution or h < 1e-9:
                    break
                h *= max(0.1, 0.9 * self.resolution / travel)  # travel is about ∝ h
            s = 1.0 if s + h >= 1.0 - 1e-12 else s + h
            self.largest = max(self.largest, travel)
            if self.collides(q_a + s * delta):
                return s, q_a + s * delta
            P = P_new
            # The next step: the one that would move this much, a little less.
            grow = 0.95 * self.resolution / travel if travel > 0.0 else 2.0
            h = min(h * min(2.0, grow), h_max)
        return None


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
) -> tuple[_Sweep, FloatArray] | VerificationFailure:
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
    return _Sweep(cache.models(scene), segment.variables, resolution), full


def _walk(
    sweep: _Sweep, segment: MotionSegment, full: FloatArray, index: int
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
            _quintic_time(fraction, float(times[i]), float(times[i + 1]))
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
