"""Pose arithmetic of the workspace term: log and exp are inverse (also near π), the
corrected target blends from the plan pose to the corrected one along a geodesic,
and the pose error is the twist that closes it."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.control.poses import PoseWork, rotation_exp, rotation_log
from tmkit.scene.transforms import axis_angle_matrix, from_rotation_translation

unit = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda a: np.linalg.norm(a) > 0.1)


@settings(max_examples=200, deadline=None)
@given(axis=unit, angle=st.floats(0.0, math.pi))
def test_log_inverts_exp(axis, angle) -> None:
    a = np.array(axis) / np.linalg.norm(axis)
    R = axis_angle_matrix(a, angle)
    w = rotation_log(R, np.zeros(3))
    assert np.linalg.norm(w) <= math.pi + 1e-9
    np.testing.assert_allclose(rotation_exp(w, np.zeros((3, 3))), R, atol=1e-7)
    if angle < math.pi - 1e-3:
        np.testing.assert_allclose(w, a * angle, atol=1e-7)


def pose(axis, angle, p) -> np.ndarray:
    a = np.array(axis, dtype=float) / np.linalg.norm(axis)
    return from_rotation_translation(axis_angle_matrix(a, angle), p)


def test_blend_ends_and_middle() -> None:
    work = PoseWork()
    T_plan = pose((0, 0, 1), 0.3, (0.5, 0.1, 0.2))
    C_left = pose((1, 0, 0), 0.2, (0.0, 0.02, 0.0))
    C_right = pose((0, 1, 0), -0.1, (0.01, 0.0, 0.0))
    corrected = C_left @ T_plan @ C_right
    out = np.zeros((4, 4))
    np.testing.assert_allclose(work.corrected_target(T_plan, C_left, C_right, 0.0, out), T_plan)
    np.testing.assert_allclose(work.corrected_target(T_plan, C_left, C_right, 1.0, out), corrected)
    half = work.corrected_target(T_plan, C_left, C_right, 0.5, out).copy()
    np.testing.assert_allclose(half[:3, 3], (T_plan[:3, 3] + corrected[:3, 3]) / 2)
    # Rotation: half-way along the geodesic, so the two halves have equal angles.
    first = rotation_log(half[:3, :3] @ T_plan[:3, :3].T, np.zeros(3))
    second = rotation_log(corrected[:3, :3] @ half[:3, :3].T, np.zeros(3))
    assert abs(np.linalg.norm(first) - np.linalg.norm(second)) < 1e-9
    np.testing.assert_allclose(half[3], [0, 0, 0, 1])


def test_error_is_the_twist_between_poses() -> None:
    work = PoseWork()
    T = pose((0, 1, 1), 0.4, (0.3, -0.2, 0.5))
    w = np.array([0.05, -0.02, 0.1])
    T_target = from_rotation_translation(
        rotation_exp(w, np.zeros((3, 3))) @ T[:3, :3], T[:3, 3] + [0.01, 0.02, -0.03]
    )
    e = work.error(T_target, T, np.zeros(6))
    np.testing.assert_allclose(e[:3], [0.01, 0.02, -0.03], atol=1e-12)
    np.testing.assert_allclose(e[3:], w, atol=1e-12)
    assert not work.error(T, T, np.zeros(6)).any()
