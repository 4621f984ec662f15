"""Time parametrization keeps the robot on the planned polyline and within its velocity
and acceleration limits, with at least one limit reached on every segment."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.control.interpolation import TrajectoryInterpolator, TrajectoryPoints
from tmkit.motion.errors import MotionError
from tmkit.motion.timing import time_parametrize


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 6), k=st.integers(1, 7))
def test_respects_limits_and_stays_on_the_polyline(seed: int, n: int, k: int) -> None:
    rng = np.random.default_rng(seed)
    waypoints = rng.uniform(-2, 2, (n, k))
    v_max = rng.uniform(0.5, 4.0, k)
    a_max = rng.uniform(1.0, 10.0, k)
    timed = time_parametrize(waypoints, v_max, a_max)
    interp = TrajectoryInterpolator(
        TrajectoryPoints(timed.times, timed.positions, timed.velocities, timed.accelerations)
    )
    p, v, a = np.zeros(k), np.zeros(k), np.zeros(k)
    peak_v = np.zeros(k)
    peak_a = np.zeros(k)
    for i in range(len(timed.times) - 1):
        t0, t1 = timed.times[i], timed.times[i + 1]
        q0, q1 = timed.positions[i], timed.positions[i + 1]
        seg_v, seg_a = np.zeros(k), np.zeros(k)
        for t in np.linspace(t0, t1, 400, endpoint=False):
            interp.evaluate(float(t), p, v, a)
            # On the segment: p = q0 + s (q1 - q0) for one s in [0, 1].
            s = np.dot(p - q0, q1 - q0) / np.dot(q1 - q0, q1 - q0)
            assert -1e-9 <= s <= 1 + 1e-9
            np.testing.assert_allclose(p, q0 + s * (q1 - q0), atol=1e-9)
            seg_v = np.maximum(seg_v, np.abs(v))
            seg_a = np.maximum(seg_a, np.abs(a))
        # Some joint runs at (almost) a limit: the duration is the shortest possible.
        assert np.max(np.maximum(seg_v / v_max, seg_a / a_max)) > 0.97
        peak_v, peak_a = np.maximum(peak_v, seg_v), np.maximum(peak_a, seg_a)
    assert np.all(peak_v <= v_max * (1 + 1e-6))
    assert np.all(peak_a <= a_max * (1 + 1e-6))


def test_speed_scale_slows_down_and_repeated_waypoints_merge() -> None:
    waypoints = np.array([[0.0, 0.0], [1.0, 0.5], [1.0, 0.5], [0.0, 1.0]])
    fast = time_parametrize(waypoints, [1.0, 1.0], [2.0, 2.0])
    slow = time_parametrize(waypoints, [1.0, 1.0], [2.0, 2.0], speed_scale=0.5)
    assert len(fast.times) == 3
    assert slow.duration == pytest.approx(2 * fast.duration)


@pytest.mark.parametrize(
    ("waypoints", "v", "a", "message"),
    [
        ([[0.0], [np.inf]], [1.0], [1.0], "not finite"),
        ([[0.0], [1.0]], [0.0], [1.0], "velocity limits must be positive"),
        ([[0.0], [1.0]], [1.0, 2.0], [1.0], "one value per variable"),
    ],
)
def test_rejects_bad_input(waypoints: list, v: list, a: list, message: str) -> None:
    with pytest.raises(MotionError, match=message):
        time_parametrize(np.array(waypoints), v, a)
