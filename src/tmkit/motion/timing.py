"""Time parametrization of joint-space paths under velocity and acceleration limits.

A planned path is a polyline of waypoints, each straight segment checked for
collision. The parametrization keeps the robot on exactly that polyline: it moves
along each segment with a quintic rest-to-rest time scaling,

    q(t) = q_i + (q_{i+1} - q_i) · (10τ³ − 15τ⁴ + 6τ⁵),  τ = t / T_i,

whose peak speed is 15/8 · |Δq| / T_i and peak acceleration 10/√3 · |Δq| / T_i². Each
segment's duration T_i is the smallest that keeps every joint within its limits.
The result is the waypoints with their times and zero velocities and accelerations:
a quintic interpolation of those points (as the controller does) reproduces this
motion exactly. Units: rad or m, per s, per s²; times in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.motion.errors import MotionError

FloatArray = npt.NDArray[np.float64]

#: Peak speed of the quintic rest-to-rest scaling, as a multiple of |Δq| / T.
QUINTIC_PEAK_VELOCITY = 15.0 / 8.0
#: Peak acceleration of the quintic rest-to-rest scaling, as a multiple of |Δq| / T².
QUINTIC_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)


@dataclass(frozen=True, eq=False)
class TimedPath:
    """Waypoints with their times, velocities and accelerations (JointTrajectory-shaped)."""

    times: FloatArray  # (n,) from 0, increasing
    positions: FloatArray  # (n, k)
    velocities: FloatArray  # (n, k)
    accelerations: FloatArray  # (n, k)

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def _check_limits(limits: FloatArray, k: int, what: str) -> FloatArray:
    limits = np.asarray(limits, dtype=np.float64)
    if limits.shape != (k,):
        raise MotionError(
            f"{what} limits must have one value per variable ({k}), got {limits.shape}"
        )
    if not np.all(np.isfinite(limits)) or np.any(limits <= 0.0):
        raise MotionError(f"{what} limits must be positive and finite, got {limits.tolist()}")
    return limits


def segment_duration(delta: FloatArray, v_max: FloatArray, a_max: FloatArray) -> float:
    """Shortest duration (s) of a rest-to-rest quintic move by ``delta`` within limits."""
    d = np.abs(delta)
    by_velocity = QUINTIC_PEAK_VELOCITY * d / v_max
    by_acceleration = np.sqrt(QUINTIC_PEAK_ACCELERATION * d / a_max)
    return float(max(np.max(by_velocity), np.max(by_acceleration)))


def time_parametrize(
    waypoints: npt.ArrayLike,
    velocity_limits: npt.ArrayLike,
    acceleration_limits: npt.ArrayLike,
    *,
    speed_scale: float = 1.0,
    min_segment_time: float = 1e-3,
) -> TimedPath:
    """Time the polyline ``waypoints`` (n, k) within the limits (k,) scaled by ``speed_scale``.

    Repeated waypoints are merged. ``speed_scale`` in (0, 1] slows the motion down
    (velocity limits × scale, acceleration limits × scale²).
    """
    points = np.asarray(waypoints, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] == 0:
        raise MotionError(f"waypoints must be an n×k array with n ≥ 1, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise MotionError("waypoints hold a value that is not finite (NaN or inf)")
    if not 0.0 < speed_scale <= 1.0:
        raise MotionError(f"speed_scale must be in (0, 1], got {speed_scale}")
    k = points.shape[1]
    v_max = _check_limits(np.asarray(velocity_limits), k, "velocity") * speed_scale
    a_max = _check_limits(np.asarray(acceleration_limits), k, "acceleration") * speed_scale**2
    kept = [points[0]]
    for q in points[1:]:
        if np.max(np.abs(q - kept[-1])) > 1e-12:
            kept.append(q)
    positions = np.array(kept)
    times = np.zeros(len(positions))
    for i in range(1, len(positions)):
        T = segment_duration(positions[i] - positions[i - 1], v_max, a_max)
        times[i] = times[i - 1] + max(T, min_segment_time)
    zeros = np.zeros_like(positions)
    return TimedPath(times, positions, zeros, zeros.copy())
