"""A motion the control loop can follow: a trajectory checked against the controller's
joints and limits, timed, and ready to evaluate without allocating.

:func:`build_motion` turns a :class:`~tmkit.control.trajectory.TrajectorySpec` into a
:class:`Motion`:

- joint names resolve to the controller's (unknown ones: ``INVALID_JOINTS``);
- every point lies within the position limits;
- an untimed trajectory is timed with :func:`tmkit.motion.timing.time_parametrize`
  (quintic rest-to-rest along each straight piece, within velocity and acceleration
  limits);
- interpolation is either *as given* (ros2_control's rule: positions only → linear,
  with velocities → cubic, with accelerations too → quintic) or *quintic* (missing
  velocities and accelerations are zero: rest-to-rest through each point);
- a trajectory whose first point is after t = 0 starts from ``start`` (the current
  reference of its joints) at t = 0;
- the interpolated velocity stays within the velocity limits (sampled between points).

Everything here runs when a goal arrives, never in the loop; :meth:`Motion.evaluate`
is what the loop calls.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.control.errors import ControlError, GoalRejectedError
from tmkit.control.interpolation import TrajectoryInterpolator, TrajectoryPoints
from tmkit.control.joints import IndexArray, JointSet
from tmkit.control.trajectory import TrajectorySpec
from tmkit.motion.errors import MotionError
from tmkit.motion.timing import time_parametrize

FloatArray = npt.NDArray[np.float64]

#: Velocity limits may be exceeded by this fraction (rounding in the client's timing).
VELOCITY_MARGIN = 1e-3
#: Positions may lie this far outside the limits (rad or m), for rounding.
POSITION_MARGIN = 1e-9
#: Samples per interval for the velocity check.
CHECK_SAMPLES = 16


class Interpolation(enum.Enum):
    AS_GIVEN = "as_given"
    QUINTIC = "quintic"


class Motion:
    """A timed trajectory over the joints ``indices`` (into the joint set)."""

    def __init__(self, indices: IndexArray, interpolator: TrajectoryInterpolator) -> None:
        self.indices = indices
        self.interpolator = interpolator
        self.duration = interpolator.end_time
        k = len(indices)
        self._position = np.zeros(k)
        self._velocity = np.zeros(k)
        self._acceleration = np.zeros(k)
        self.start = np.zeros(k)
        self.end = np.zeros(k)
        interpolator.evaluate(0.0, self.start, self._velocity, self._acceleration)
        interpolator.evaluate(self.duration, self.end, self._velocity, self._acceleration)

    def __len__(self) -> int:
        return len(self.indices)

    def evaluate(self, t: float, position: FloatArray, velocity: FloatArray) -> None:
        """Write the reference at ``t`` (s from the motion's start) into the entries of
        its joints in the full vectors ``position`` and ``velocity``."""
        self.interpolator.evaluate(t, self._position, self._velocity, self._acceleration)
        np.put(position, self.indices, self._position)
        np.put(velocity, self.indices, self._velocity)

    def progress(self, t: float) -> float:
        """Fraction of the motion done at ``t``, in [0, 1]."""
        if self.duration <= 0.0:
            return 1.0
        return min(1.0, max(0.0, t / self.duration))


@dataclass(frozen=True)
class Timing:
    """How untimed trajectories are timed: ``speed_scale`` ∈ (0, 1] of the limits."""

    speed_scale: float = 1.0


def build_motion(
    spec: TrajectorySpec,
    joints: JointSet,
    *,
    interpolation: Interpolation,
    start: FloatArray | None = None,
    timing: Timing | None = None,
    what: str = "the trajectory",
) -> Motion:
    """The :class:`Motion` of ``spec`` (see the module docstring). ``start`` holds the
    current reference of the joints of ``spec`` (in its order)."""
    indices = joints.indices(spec.joint_names, what)
    lower, upper = joints.lower[indices], joints.upper[indices]
    v_max, a_max = joints.velocity[indices], joints.acceleration[indices]
    positions = spec.positions
    for bound, sign, word in ((lower, -1.0, "below its lower"), (upper, 1.0, "above its upper")):
        outside = sign * (positions - bound) > POSITION_MARGIN
        if np.any(outside):
            i, j = (int(x) for x in np.argwhere(outside)[0])
            raise GoalRejectedError(
                f"{what}: point {i}, joint {spec.joint_names[j]} at {positions[i, j]:.6g} is "
                f"{word} limit {bound[j]:.6g}",
                expected=f"values within [{lower[j]:.6g}, {upper[j]:.6g}]",
            )
    if spec.times is None:
        try:
            timed = time_parametrize(
                positions, v_max, a_max, speed_scale=(timing or Timing()).speed_scale
            )
        except MotionError as error:
            raise GoalRejectedError(f"{what}: cannot be timed: {error.message}") from error
        times, p = timed.times, timed.positions
        v: FloatArray | None = timed.velocities
        a: FloatArray | None = timed.accelerations
    else:
        times, p = np.asarray(spec.times), positions
        v, a = spec.velocities, spec.accelerations
        if interpolation is Interpolation.QUINTIC:
            v = np.zeros_like(p) if v is None else v
            a = np.zeros_like(p) if a is None else a
        if times[0] > 0.0:
            if start is None:
                raise GoalRejectedError(f"{what}: its first point is at {times[0]} s, not at 0 s")
            times = np.r_[0.0, times]
            p = np.vstack([np.asarray(start, dtype=np.float64).reshape(1, -1), p])
            v = None if v is None else np.vstack([np.zeros((1, p.shape[1])), v])
            a = None if a is None else np.vstack([np.zeros((1, p.shape[1])), a])
    try:
        interpolator = TrajectoryInterpolator(TrajectoryPoints(times, p, v, a))
    except ControlError as error:
        raise GoalRejectedError(f"{what}: {error.message}") from error
    _check_velocity(interpolator, spec.joint_names, v_max, what)
    return Motion(indices, interpolator)


def _check_velocity(
    interpolator: TrajectoryInterpolator,
    names: tuple[str, ...],
    v_max: FloatArray,
    what: str,
) -> None:
    k = interpolator.dof
    p, v, a = np.zeros(k), np.zeros(k), np.zeros(k)
    times = interpolator.times
    allowed = v_max * (1.0 + VELOCITY_MARGIN) + 1e-9
    for i in range(len(times) - 1):
        for t in np.linspace(times[i], times[i + 1], CHECK_SAMPLES + 1)[:-1]:
            interpolator.evaluate(float(t) + 1e-12, p, v, a)
            over = np.abs(v) > allowed
            if np.any(over):
                j = int(np.argmax(np.abs(v) - allowed))
                raise GoalRejectedError(
                    f"{what}: joint {names[j]} would move at {abs(v[j]):.4g} between points "
                    f"{i} and {i + 1}, above its velocity limit {v_max[j]:.4g}",
                    expected="a slower trajectory (later time_from_start)",
                )
