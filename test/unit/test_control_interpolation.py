"""Trajectory interpolation: matches its points, derivatives agree with finite
differences, and evaluation allocates no arrays."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.control.errors import ControlError
from tmkit.control.interpolation import Interpolation, TrajectoryInterpolator, TrajectoryPoints


def random_points(seed: int, n: int, k: int, kind: Interpolation) -> TrajectoryPoints:
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.1, 1.0, n)) - 0.1
    times[0] = 0.0
    p = rng.uniform(-2, 2, (n, k))
    v = rng.uniform(-1, 1, (n, k)) if kind is not Interpolation.LINEAR else None
    a = rng.uniform(-1, 1, (n, k)) if kind is Interpolation.QUINTIC else None
    return TrajectoryPoints(times, p, v, a)


def sample(interp: TrajectoryInterpolator, t: float) -> tuple[np.ndarray, ...]:
    p, v, a = (np.zeros(interp.dof) for _ in range(3))
    interp.evaluate(t, p, v, a)
    return p, v, a


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 6),
    k=st.integers(1, 7),
    kind=st.sampled_from(list(Interpolation)),
)
def test_matches_points_and_finite_differences(
    seed: int, n: int, k: int, kind: Interpolation
) -> None:
    points = random_points(seed, n, k, kind)
    interp = TrajectoryInterpolator(points)
    assert interp.interpolation is kind
    for i, t in enumerate(points.times[:-1]):
        p, v, a = sample(interp, float(t))
        np.testing.assert_allclose(p, points.positions[i], atol=1e-9)
        if points.velocities is not None:
            np.testing.assert_allclose(v, points.velocities[i], atol=1e-9)
        if points.accelerations is not None:
            np.testing.assert_allclose(a, points.accelerations[i], atol=1e-7)
        # Just before the next point, the interpolant reaches it.
        t_next = float(points.times[i + 1]) - 1e-9
        p_end, v_end, _ = sample(interp, t_next)
        np.testing.assert_allclose(p_end, points.positions[i + 1], atol=1e-6)
        if points.velocities is not None:
            np.testing.assert_allclose(v_end, points.velocities[i + 1], atol=1e-5)
    # Derivatives against central differences inside each segment.
    h = 1e-6
    for t0, t1 in zip(points.times[:-1], points.times[1:], strict=True):
        t = float(t0 + 0.37 * (t1 - t0))
        p_minus, v_minus, _ = sample(interp, t - h)
        p_plus, v_plus, _ = sample(interp, t + h)
        _, v, a = sample(interp, t)
        np.testing.assert_allclose(v, (p_plus - p_minus) / (2 * h), atol=1e-5)
        if kind is not Interpolation.LINEAR:
            np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * h), atol=1e-4)


def test_holds_before_and_after() -> None:
    points = random_points(1, 3, 2, Interpolation.QUINTIC)
    interp = TrajectoryInterpolator(points)
    p, v, a = sample(interp, -1.0)
    np.testing.assert_array_equal(p, points.positions[0])
    assert not v.any() and not a.any()
    p, v, a = sample(interp, 1e6)
    np.testing.assert_array_equal(p, points.positions[-1])
    assert not v.any() and not a.any()


def test_evaluate_allocates_no_arrays() -> None:
    # Wide arrays (2000 joints, 16 kB each), so that any temporary array would be seen
    # in the peak of traced memory (numpy caches small buffers, which would hide it).
    points = random_points(2, 8, 2000, Interpolation.QUINTIC)
    interp = TrajectoryInterpolator(points)
    p, v, a = (np.zeros(2000) for _ in range(3))
    times = [float(t) for t in np.linspace(-0.5, points.times[-1] + 0.5, 2000)]
    interp.evaluate(times[0], p, v, a)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for t in times:
        interp.evaluate(t, p, v, a)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # What remains is the interpreter's own small objects (floats, ints).
    assert peak - before < 4096


@pytest.mark.parametrize(
    ("times", "positions", "message"),
    [
        ([0.0, 0.0], [[0.0], [1.0]], "strictly increasing"),
        ([0.0, 1.0], [[0.0], [np.nan]], "not finite"),
        ([0.0], [0.0], "n×k positions"),
    ],
)
def test_rejects_bad_points(times: list[float], positions: list, message: str) -> None:
    with pytest.raises(ControlError, match=message):
        TrajectoryPoints(np.array(times), np.array(positions))
