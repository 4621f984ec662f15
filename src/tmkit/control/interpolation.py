"""Interpolating joint trajectories between their points, as ros2_control does.

A trajectory is points (positions, and optionally velocities and accelerations) at
increasing times. Between two points the interpolant is

- linear when the points carry positions only,
- a cubic Hermite polynomial when they carry velocities,
- a quintic Hermite polynomial when they also carry accelerations,

so positions, velocities and accelerations match at every point. Before the first
point the trajectory holds the first point; after the last, the last.

:class:`TrajectoryInterpolator` is built once per trajectory (it precomputes each
segment's polynomial coefficients) and :meth:`TrajectoryInterpolator.evaluate`
writes into caller-owned arrays, allocating nothing: it is used in the 1 kHz loop.
Units: positions rad or m, velocities per s, accelerations per s², times s.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import numpy.typing as npt

from tmkit.control.errors import ControlError

FloatArray = npt.NDArray[np.float64]


class Interpolation(Enum):
    LINEAR = 1
    CUBIC = 3
    QUINTIC = 5


@dataclass(frozen=True, eq=False)
class TrajectoryPoints:
    """Points of a joint trajectory: ``times`` (n,), ``positions`` (n, k), and
    optionally ``velocities`` and ``accelerations`` (n, k)."""

    times: FloatArray
    positions: FloatArray
    velocities: FloatArray | None = None
    accelerations: FloatArray | None = None

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=np.float64)
        positions = np.asarray(self.positions, dtype=np.float64)
        if positions.ndim != 2 or times.shape != (positions.shape[0],) or len(times) == 0:
            raise ControlError(
                f"a trajectory needs n times and n×k positions, got times {times.shape} "
                f"and positions {positions.shape}"
            )
        if np.any(np.diff(times) <= 0.0) or times[0] < 0.0:
            raise ControlError("trajectory times must be non-negative and strictly increasing")
        for name in ("velocities", "accelerations"):
            value = getattr(self, name)
            if value is not None and np.asarray(value).shape != positions.shape:
                raise ControlError(f"trajectory {name} must have the shape of the positions")
        if self.accelerations is not None and self.velocities is None:
            raise ControlError("a trajectory with accelerations must also have velocities")
        arrays = [times, positions, self.velocities, self.accelerations]
        if not all(a is None or np.all(np.isfinite(a)) for a in arrays):
            raise ControlError("a trajectory holds a value that is not finite (NaN or inf)")

    @property
    def interpolation(self) -> Interpolation:
        if self.accelerations is not None:
            return Interpolation.QUINTIC
        if self.velocities is not None:
            return Interpolation.CUBIC
        return Interpolation.LINEAR


def _hermite_coefficients(
    p0: FloatArray,
    v0: FloatArray,
    a0: FloatArray,
    p1: FloatArray,
    v1: FloatArray,
    a1: FloatArray,
    T: float,
) -> FloatArray:
    """Coefficients c[0..5] (6, k) of p(s) = Σ c_j s^j on s ∈ [0, T] matching p, v, a."""
    c = np.zeros((6, p0.shape[0]))
    c[0], c[1], c[2] = p0, v0, a0 / 2.0
    T2, T3, T4, T5 = T**2, T**3, T**4, T**5
    dp = p1 - p0
    c[3] = (20 * dp - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T3)
    c[4] = (-30 * dp + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T4)
    c[5] = (12 * dp - 6 * (v1 + v0) * T + (a1 - a0) * T2) / (2 * T5)
    return c


class TrajectoryInterpolator:
    """Evaluates a :class:`TrajectoryPoints` at any time without allocating."""

    def __init__(self, points: TrajectoryPoints) -> None:
        n, k = points.positions.shape
        self.times = np.array(points.times, dtype=np.float64)
        self.dof = k
        self.interpolation = points.interpolation
        zeros = np.zeros((n, k))
        p = np.asarray(points.positions, dtype=np.float64)
        v = zeros if points.velocities is None else np.asarray(points.velocities, np.float64)
        a = zeros if points.accelerations is None else np.asarray(points.accelerations, np.float64)
        self._first = (p[0].copy(), np.zeros(k), np.zeros(k))
        self._last = (p[-1].copy(), np.zeros(k), np.zeros(k))
        # Coefficients per segment: (n-1, 6, k); linear and cubic fit in the quintic form.
        self._coefficients = np.zeros((max(n - 1, 0), 6, k))
        for i in range(n - 1):
            T = float(self.times[i + 1] - self.times[i])
            if self.interpolation is Interpolation.LINEAR:
                self._coefficients[i, 0] = p[i]
                self._coefficients[i, 1] = (p[i + 1] - p[i]) / T
            elif self.interpolation is Interpolation.CUBIC:
                dp = p[i + 1] - p[i]
                self._coefficients[i, 0] = p[i]
                self._coefficients[i, 1] = v[i]
                self._coefficients[i, 2] = (3 * dp - (2 * v[i] + v[i + 1]) * T) / T**2
                self._coefficients[i, 3] = (-2 * dp + (v[i] + v[i + 1]) * T) / T**3
            else:
                self._coefficients[i] = _hermite_coefficients(
                    p[i], v[i], a[i], p[i + 1], v[i + 1], a[i + 1], T
                )
        # Per segment, the coefficients of position, velocity and acceleration as
        # ready-made row views, so evaluation indexes lists and allocates nothing.
        self._position_terms: list[tuple[FloatArray, ...]] = []
        self._velocity_terms: list[tuple[FloatArray, ...]] = []
        self._acceleration_terms: list[tuple[FloatArray, ...]] = []
        for c in self._coefficients:
            dc = np.array([j * c[j] for j in range(1, 6)])
            ddc = np.array([j * (j - 1) * c[j] for j in range(2, 6)])
            self._position_terms.append(tuple(c))
            self._velocity_terms.append(tuple(dc))
            self._acceleration_terms.append(tuple(ddc))
        self._time_list = [float(x) for x in self.times]
        self._segment = 0

    @property
    def start_time(self) -> float:
        return self._time_list[0]

    @property
    def end_time(self) -> float:
        return self._time_list[-1]

    def segment_at(self, t: float) -> int:
        """Index of the segment holding time ``t`` (-1 before the start, n-1 after the end)."""
        times = self._time_list
        if t < times[0]:
            return -1
        if t >= times[-1]:
            return len(times) - 1
        i = self._segment
        if not times[i] <= t < times[i + 1]:
            i = int(np.searchsorted(self.times, t, side="right")) - 1
        self._segment = i
        return i

    def evaluate(
        self, t: float, position: FloatArray, velocity: FloatArray, acceleration: FloatArray
    ) -> int:
        """Write the reference at time ``t`` (s) into the three arrays; the segment index."""
        i = self.segment_at(t)
        if i < 0 or i >= len(self._time_list) - 1:
            p, v, a = self._first if i < 0 else self._last
            position[:] = p
            velocity[:] = v
            acceleration[:] = a
            return i
        s = t - self._time_list[i]
        _horner(self._position_terms[i], s, position)
        _horner(self._velocity_terms[i], s, velocity)
        _horner(self._acceleration_terms[i], s, acceleration)
        return i


def _horner(terms: tuple[FloatArray, ...], s: float, out: FloatArray) -> None:
    """out = Σ_j terms[j] s^j, in place (Horner's scheme)."""
    np.multiply(terms[-1], s, out=out)
    for j in range(len(terms) - 2, 0, -1):
        out += terms[j]
        out *= s
    out += terms[0]
