"""A joint trajectory as a goal gives it: joint names and points, checked for shape.

:func:`trajectory_spec` checks what can be checked without the controller: one name
per column, no repeated name, at least one point, positions (and velocities and
accelerations, when given) of one row per point and one value per joint, all finite,
times (when given) non-negative and strictly increasing, accelerations only with
velocities. Each problem is a :class:`~tmkit.control.errors.GoalRejectedError` naming the
trajectory (``what``), the point and the joint. Units: rad or m, per s, per s²; s.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from tmkit.control.codes import ResultCode
from tmkit.control.errors import GoalRejectedError

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class TrajectorySpec:
    """Points over ``joint_names``: ``positions`` (n, k); ``times`` (n,) s from the
    trajectory's start, or ``None`` when untimed; ``velocities``/``accelerations``
    (n, k) or ``None``. Build it with :func:`trajectory_spec` (which checks it)."""

    joint_names: tuple[str, ...]
    positions: FloatArray
    times: FloatArray | None = None
    velocities: FloatArray | None = None
    accelerations: FloatArray | None = None

    @property
    def point_count(self) -> int:
        return int(self.positions.shape[0])


def _optional_matrix(
    values: npt.ArrayLike | None, n: int, k: int, what: str, field: str
) -> FloatArray | None:
    return None if values is None else _matrix(values, n, k, what, field)


def _matrix(values: npt.ArrayLike, n: int, k: int, what: str, field: str) -> FloatArray:
    rows = [np.asarray(row, dtype=np.float64).reshape(-1) for row in cast(Iterable[Any], values)]
    if len(rows) != n:
        raise GoalRejectedError(f"{what}: {len(rows)} rows of {field} for {n} points")
    for i, row in enumerate(rows):
        if row.shape != (k,):
            raise GoalRejectedError(
                f"{what}: point {i} has {row.shape[0]} {field} for {k} joints",
                expected=f"{k} values (one per joint) or none",
            )
    array = np.array(rows).reshape(n, k)
    if not np.all(np.isfinite(array)):
        i, j = (int(x) for x in np.argwhere(~np.isfinite(array))[0])
        raise GoalRejectedError(f"{what}: point {i}, {field[:-1]} {j}: {array[i, j]} is not finite")
    array.setflags(write=False)
    return array


def trajectory_spec(
    joint_names: Sequence[str],
    positions: npt.ArrayLike,
    *,
    times: npt.ArrayLike | None = None,
    velocities: npt.ArrayLike | None = None,
    accelerations: npt.ArrayLike | None = None,
    what: str = "the trajectory",
) -> TrajectorySpec:
    """A checked :class:`TrajectorySpec` (see the module docstring)."""
    names = tuple(joint_names)
    if not names:
        raise GoalRejectedError(f"{what} names no joints", ResultCode.INVALID_JOINTS)
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise GoalRejectedError(f"{what} names joint(s) twice: {', '.join(twice)}")
    rows = list(cast(Iterable[Any], positions))
    n, k = len(rows), len(names)
    if n == 0:
        raise GoalRejectedError(f"{what} has no points", expected="at least one point")
    p = _matrix(rows, n, k, what, "positions")
    v = _optional_matrix(velocities, n, k, what, "velocities")
    a = _optional_matrix(accelerations, n, k, what, "accelerations")
    if a is not None and v is None:
        raise GoalRejectedError(f"{what} has accelerations but no velocities")
    t = None
    if times is not None:
        t = np.array(times, dtype=np.float64).reshape(-1)
        if t.shape != (n,):
            raise GoalRejectedError(f"{what}: {t.shape[0]} times for {n} points")
        if not np.all(np.isfinite(t)):
            raise GoalRejectedError(f"{what}: a point's time is not finite")
        if t[0] < 0.0:
            raise GoalRejectedError(f"{what}: point 0 has a negative time {t[0]} s")
        steps = np.diff(t)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0)) + 1
            raise GoalRejectedError(
                f"{what}: point {i} is at {t[i]} s, not after point {i - 1} at {t[i - 1]} s",
                expected="strictly increasing time_from_start",
            )
        t.setflags(write=False)
    return TrajectorySpec(names, p, t, v, a)
