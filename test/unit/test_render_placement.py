"""Placement errors: distances and rotation angles between planned and measured poses, the
worst first, and clear errors for objects that were not measured or poses that are not
poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tmkit.render.errors import RenderError
from tmkit.render.placement import angle_between, placement_errors


def quaternion_about_z(angle: float) -> list[float]:
    return [0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)]


def test_errors_are_distances_and_angles_worst_first() -> None:
    planned = {
        "glass": [0.5, 0.1, 0.8, *quaternion_about_z(0.0)],
        "bowl": [0.6, -0.2, 0.8, *quaternion_about_z(0.3)],
    }
    measured = {
        "glass": [0.503, 0.104, 0.8, *quaternion_about_z(0.1)],  # 5 mm off, 0.1 rad
        "bowl": [0.6, -0.2, 0.801, *quaternion_about_z(0.3)],  # 1 mm off
        "other": [0.0] * 6 + [1.0],
    }
    result = placement_errors(planned, measured)
    assert [r.name for r in result] == ["glass", "bowl"]
    assert result[0].position_error == pytest.approx(0.005)
    assert result[0].angle_error == pytest.approx(0.1)
    assert result[1].position_error == pytest.approx(0.001)
    assert result[1].angle_error == pytest.approx(0.0, abs=1e-6)
    assert result[0].describe() == "glass: 5.0 mm, 5.7 deg"


@pytest.mark.parametrize("angle", [0.0, 0.5, 1.5, 3.0])
def test_the_angle_ignores_the_quaternion_sign(angle: float) -> None:
    rng = np.random.default_rng(3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    q = [*(axis * math.sin(angle / 2)), math.cos(angle / 2)]
    identity = [0.0, 0.0, 0.0, 1.0]
    assert angle_between(identity, q) == pytest.approx(angle, abs=1e-6)
    assert angle_between(identity, [-v for v in q]) == pytest.approx(angle, abs=1e-6)


def test_an_unmeasured_object_names_what_was_measured() -> None:
    with pytest.raises(RenderError, match="no measured pose for bowl") as caught:
        placement_errors({"bowl": [0.0] * 6 + [1.0]}, {"glass": [0.0] * 6 + [1.0]})
    assert "glass" in str(caught.value)


def test_a_pose_that_is_not_finite_is_an_error() -> None:
    with pytest.raises(RenderError, match="7 finite numbers"):
        placement_errors({"a": [math.nan] * 7}, {"a": [0.0] * 6 + [1.0]})
    with pytest.raises(RenderError, match="zero length"):
        angle_between([0.0] * 4, [0.0, 0.0, 0.0, 1.0])
