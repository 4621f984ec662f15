"""Straight-line Cartesian motion: the tip frame moves along a straight line in the
workspace (an approach, a lift), its orientation turning uniformly (about one fixed
axis) from the start's to the target's.

The line is cut into steps of at most ``cartesian_step`` (m) and ``cartesian_angle_step``
(rad). Each step's pose is reached by a short damped-least-squares descent from the
previous step's solution (:func:`tmkit.motion.ik.descend`, to 0.1 mm and 1 mrad), and
must be:

- continuous: no joint moves more than ``cartesian_joint_jump`` (rad) in one step (a
  larger jump means the arm flipped through a singularity or changed branch);
- collision-free, and so must the joint-space motion from the previous step, checked at
  the motion ``resolution`` (rad).

Any failure raises :class:`~tmkit.motion.errors.MotionPlanningError` saying how far the
motion got, with the colliding frames seen. The output keeps only the waypoints needed:
consecutive kept waypoints are joined by straight joint-space motions (as the time
parametrization and the controller move) along which the hand stays within
``cartesian_line_tolerance`` (m) of the line and the motion is collision-free.
"""

from __future__ import annotations

import math
from typing import NoReturn

import numpy as np
import numpy.typing as npt

from tmkit.motion.cancel import Budget
from tmkit.motion.errors import MotionPlanningError
from tmkit.motion.goals import Orientation, PoseGoal
from tmkit.motion.ik import descend, rotation_vector
from tmkit.motion.settings import MotionSettings
from tmkit.motion.validity import ChainValidity
from tmkit.scene.chain import Chain
from tmkit.scene.transforms import axis_angle_matrix

FloatArray = npt.NDArray[np.float64]

#: Tolerances of each step's pose: 0.1 mm and 1 mrad.
STEP_POSITION_TOLERANCE = 1e-4
STEP_ROTATION_TOLERANCE = 1e-3
#: Iterations of each step's descent (it starts next to the solution).
STEP_ITERATIONS = 60
#: How far (rad) the hand's orientation may turn away from the line's between kept waypoints.
LINE_ANGLE_TOLERANCE = 0.02


def _rotation(vector: FloatArray) -> FloatArray:
    angle = float(np.linalg.norm(vector))
    if angle < 1e-12:
        return np.eye(3)
    return np.asarray(axis_angle_matrix(tuple(float(v) for v in vector / angle), angle))


class _Line:
    """The straight line from pose ``T0`` to ``T1``: position and orientation at s ∈ [0, 1]."""

    def __init__(self, T0: FloatArray, T1: FloatArray) -> None:
        self.p0, self.p1 = T0[:3, 3].copy(), T1[:3, 3].copy()
        self.R0 = T0[:3, :3].copy()
        self.turn = rotation_vector(self.R0.T @ T1[:3, :3])  # in the start's tip axes
        self.length = float(np.linalg.norm(self.p1 - self.p0))
        self.angle = float(np.linalg.norm(self.turn))

    def pose(self, s: float) -> FloatArray:
        T = np.eye(4)
        T[:3, :3] = self.R0 @ _rotation(s * self.turn)
        T[:3, 3] = self.p0 + s * (self.p1 - self.p0)
        return T

    def distance(self, point: FloatArray) -> float:
        """Distance (m) of ``point`` from the line segment."""
        direction = self.p1 - self.p0
        if self.length < 1e-12:
            return float(np.linalg.norm(point - self.p0))
        s = float(np.clip(np.dot(point - self.p0, direction) / self.length**2, 0.0, 1.0))
        return float(np.linalg.norm(point - (self.p0 + s * direction)))


def _motion_free(validity: ChainValidity, q_a: FloatArray, q_b: FloatArray, step: float) -> bool:
    """Whether the straight joint motion q_a → q_b is free, checked every ``step`` rad."""
    count = max(1, math.ceil(float(np.linalg.norm(q_b - q_a)) / step))
    return all(validity.is_valid(q_a + (i / count) * (q_b - q_a)) for i in range(1, count + 1))


def cartesian_path(
    chain: Chain,
    validity: ChainValidity,
    bounds: tuple[FloatArray, FloatArray],
    start: FloatArray,
    T_world_target: FloatArray,
    settings: MotionSettings,
    budget: Budget,
) -> FloatArray:
    """Waypoints (chain values, one row each) moving the tip from its pose at ``start``
    along the straight line to ``T_world_target``."""
    line = _Line(chain.fk(start), np.asarray(T_world_target, dtype=np.float64))
    steps = max(
        1,
        math.ceil(line.length / settings.cartesian_step),
        math.ceil(line.angle / settings.cartesian_angle_step),
    )
    tip = chain.tip
    points = [np.array(start, dtype=np.float64)]
    for i in range(1, steps + 1):
        budget.check()
        if budget.expired():
            _fail(tip, line, (i - 1) / steps, "the time ran out", validity)
        goal = PoseGoal(
            line.pose(i / steps),
            Orientation.FULL,
            STEP_POSITION_TOLERANCE,
            STEP_ROTATION_TOLERANCE,
        )
        previous = points[-1]
        q = descend(chain, goal, previous, bounds, STEP_ITERATIONS)
        if q is None:
            _fail(tip, line, (i - 1) / steps, "the arm cannot follow the line (IK)", validity)
        jump = float(np.max(np.abs(q - previous)))
        if jump > settings.cartesian_joint_jump:
            _fail(
                tip,
                line,
                (i - 1) / steps,
                f"a joint would jump by {jump:.3f} rad in one step (a singularity)",
                validity,
            )
        if not validity.is_valid(q, examine=True) or not _motion_free(
            validity, previous, q, settings.resolution
        ):
            _fail(tip, line, (i - 1) / steps, "collision", validity)
        points.append(q)
    return _keep_needed(chain, validity, line, np.array(points), settings)


def _keep_needed(
    chain: Chain,
    validity: ChainValidity,
    line: _Line,
    points: FloatArray,
    settings: MotionSettings,
) -> FloatArray:
    """The fewest of ``points`` whose straight joint motions keep the hand on the line."""
    kept = [0]
    a, n = 0, len(points) - 1
    while a < n:
        b = a + 1
        while b < n and _joinable(chain, validity, line, points, a, b + 1, settings):
            b += 1
        kept.append(b)
        a = b
    return points[kept]


def _joinable(
    chain: Chain,
    validity: ChainValidity,
    line: _Line,
    points: FloatArray,
    a: int,
    b: int,
    settings: MotionSettings,
) -> bool:
    q_a, q_b = points[a], points[b]
    samples, n = 2 * (b - a), len(points) - 1
    for j in range(1, samples):
        T = chain.fk(q_a + (j / samples) * (q_b - q_a))
        if line.distance(T[:3, 3]) > settings.cartesian_line_tolerance:
            return False
        R_line = line.pose((a + (j / samples) * (b - a)) / n)[:3, :3]
        if float(np.linalg.norm(rotation_vector(R_line.T @ T[:3, :3]))) > LINE_ANGLE_TOLERANCE:
            return False
    return _motion_free(validity, q_a, q_b, settings.resolution)


def _fail(tip: str, line: _Line, fraction: float, why: str, validity: ChainValidity) -> NoReturn:
    raise MotionPlanningError(
        f"the straight-line motion of '{tip}' stops at {100.0 * fraction:.0f} % "
        f"({fraction * line.length:.3f} of {line.length:.3f} m): {why}",
        colliding_frames=validity.log.pairs(),
    )
