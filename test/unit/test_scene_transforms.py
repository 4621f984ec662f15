"""SE(3) helpers: conventions, round trips and inverses."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.scene import transforms as tf

angle = st.floats(-math.pi, math.pi)
coordinate = st.floats(-5, 5)
quaternion = st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(c * c for c in q) > 1e-3)


@settings(max_examples=100, deadline=None)
@given(quaternion, st.tuples(coordinate, coordinate, coordinate))
def test_quaternion_round_trip_and_inverse(q, t) -> None:
    T = tf.from_translation_quaternion(t, q)
    assert tf.is_rigid(T)
    translation, q2 = tf.to_translation_quaternion(T)
    assert np.allclose(tf.from_translation_quaternion(translation, q2), T, atol=1e-9)
    assert q2[3] >= 0
    assert np.allclose(tf.inverse(T) @ T, np.eye(4), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(angle, angle, angle)
def test_rpy_is_z_y_x_euler(r, p, y) -> None:
    def rot(axis, a):
        return tf.axis_angle_matrix(axis, a)

    expected = rot((0, 0, 1), y) @ rot((0, 1, 0), p) @ rot((1, 0, 0), r)
    assert np.allclose(tf.rpy_to_matrix((r, p, y)), expected, atol=1e-12)


def test_quaternion_order_is_xyzw() -> None:
    half = math.sqrt(0.5)
    R = tf.quaternion_to_matrix((0, 0, half, half))  # 90 degrees about z
    assert np.allclose(R @ [1, 0, 0], [0, 1, 0])


def test_composition_maps_child_coordinates_to_parent() -> None:
    T_a_b = tf.from_translation_rpy((1, 0, 0), (0, 0, math.pi / 2))
    T_b_c = tf.from_translation_rpy((0, 2, 0))
    p_c = np.array([0, 0, 0, 1.0])
    assert np.allclose((T_a_b @ T_b_c) @ p_c, [-1, 0, 0, 1])


def test_frozen_is_read_only_and_zero_quaternion_is_refused() -> None:
    T = tf.frozen(np.eye(4))
    assert not T.flags.writeable
    try:
        tf.quaternion_to_matrix((0, 0, 0, 0))
    except ValueError:
        pass
    else:
        raise AssertionError("a zero quaternion is not a rotation")
