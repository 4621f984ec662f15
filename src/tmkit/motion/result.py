"""What a planning request returns: the timed motion, where it ends, and statistics;
and the velocity and acceleration limits it was timed with."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.motion.settings import DEFAULT_VELOCITY_LIMIT, MotionSettings
from tmkit.motion.timing import time_parametrize
from tmkit.plan.model import MotionSegment
from tmkit.scene.config import Configuration, VariableTable

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class MotionStatistics:
    """How a request went. Times in s; ``path_length`` in rad (Euclidean, joint space);
    ``attempts`` is 2 when the first motion failed the re-check and was planned again at
    a finer resolution. For a Cartesian motion, ``planning_time`` is its IK steps."""

    planner: str
    total_time: float = 0.0
    ik_time: float = 0.0
    planning_time: float = 0.0
    simplify_time: float = 0.0
    verify_time: float = 0.0
    validity_checks: int = 0
    goal_states: int = 0
    raw_waypoints: int = 0
    waypoints: int = 0
    path_length: float = 0.0
    attempts: int = 1


@dataclass(frozen=True)
class MotionResult:
    """A timed motion of a chain (``segment``: its variables, waypoints and times,
    JointTrajectory-shaped), the full configuration it ends at (``final``), and
    ``statistics``."""

    segment: MotionSegment
    final: Configuration
    statistics: MotionStatistics


def timing_limits(
    table: VariableTable, names: Sequence[str], settings: MotionSettings
) -> tuple[FloatArray, FloatArray]:
    """(velocity, acceleration) limits of ``names``: the URDF's velocity (or
    :data:`~tmkit.motion.settings.DEFAULT_VELOCITY_LIMIT`), and that divided by the
    settings' ``acceleration_time`` (URDF has no acceleration limits)."""
    velocity = np.array(
        [
            v.velocity if v.velocity is not None and v.velocity > 0.0 else DEFAULT_VELOCITY_LIMIT
            for v in (table[name] for name in names)
        ],
        dtype=np.float64,
    )
    return velocity, velocity / settings.acceleration_time


def timed_segment(
    table: VariableTable, names: Sequence[str], waypoints: FloatArray, settings: MotionSettings
) -> MotionSegment:
    """The waypoints timed rest-to-rest along each straight piece within the limits
    (:func:`~tmkit.motion.timing.time_parametrize`), as a :class:`MotionSegment`."""
    velocity, acceleration = timing_limits(table, names, settings)
    timed = time_parametrize(
        waypoints, velocity, acceleration, speed_scale=float(settings.velocity_scale)
    )
    return MotionSegment(tuple(names), timed.positions, timed.times)


def path_length(waypoints: FloatArray) -> float:
    """Length of a joint-space polyline (rad, Euclidean)."""
    if len(waypoints) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1)))
