"""The overview camera: a proper rotation looking at the target, and every corner of
the box it frames inside the field of view, some of them at its edge."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.sim import SimError
from tmkit.sim.camera import look_at, overview

coordinate = st.floats(-3.0, 3.0)
size = st.floats(0.05, 3.0)


def test_look_at_points_minus_z_at_the_target_with_z_up() -> None:
    R = look_at((2.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(-R[:, 2], (-1.0, 0.0, 0.0))
    np.testing.assert_allclose(R[:, 1], (0.0, 0.0, 1.0))  # up
    straight_down = look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(-straight_down[:, 2], (0.0, 0.0, -1.0))
    with pytest.raises(SimError):
        look_at((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))


@settings(max_examples=50, deadline=None)
@given(st.tuples(coordinate, coordinate, coordinate), st.tuples(size, size, size))
def test_every_corner_is_in_view(centre: tuple, extent: tuple) -> None:
    lower = np.array(centre) - np.array(extent) / 2
    upper = np.array(centre) + np.array(extent) / 2
    eye, R = overview(lower, upper, fovy_deg=45.0, aspect=4 / 3)
    tan_y = math.tan(math.radians(22.5))
    worst = 0.0
    for corner in np.array(np.meshgrid(*zip(lower, upper, strict=True))).reshape(3, -1).T:
        p = R.T @ (corner - eye)  # camera coordinates: looking along -z
        assert p[2] < 0
        worst = max(worst, abs(p[1]) / -p[2] / tan_y, abs(p[0]) / -p[2] / (tan_y * 4 / 3))
    assert 0.8 < worst <= 1.0 + 1e-9  # in view, and not far away


def test_a_bad_box_is_refused() -> None:
    with pytest.raises(SimError, match="bad box"):
        overview((1.0, 0.0, 0.0), (0.0, 1.0, 1.0))
