"""SE(3) helpers on 4×4 homogeneous matrices.

The convention of the whole scene layer: a transform ``T_a_b`` is a numpy float64 array
of shape (4, 4) that maps coordinates in frame ``b`` to coordinates in frame ``a``::

    p_a = T_a_b @ p_b          (p as homogeneous [x, y, z, 1])
    T_a_c = T_a_b @ T_b_c

Rotations given as quaternions use the order ``(x, y, z, w)`` (TMKit, ROS); roll-pitch-yaw
``(r, p, y)`` means ``R = Rz(y) @ Ry(p) @ Rx(r)`` (URDF, TMKit). Values held by scene
objects are read-only arrays (:func:`frozen`). Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

Transform = npt.NDArray[np.float64]
"""A 4×4 homogeneous transform ``T_a_b`` (see the module docstring)."""

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]


def frozen(T: npt.ArrayLike) -> Transform:
    """A read-only float64 copy of ``T`` (shared safely between scene values)."""
    array = np.array(T, dtype=np.float64)
    array.flags.writeable = False
    return array


def identity() -> Transform:
    """The identity transform (a new, writable array)."""
    return np.eye(4)


def quaternion_to_matrix(q_xyzw: Sequence[float]) -> npt.NDArray[np.float64]:
    """The 3×3 rotation matrix of a quaternion ``(x, y, z, w)``; it is normalized first.

    A quaternion of (near) zero norm has no rotation: it raises ``ValueError``.
    """
    x, y, z, w = (float(c) for c in q_xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm < 1e-12:
        raise ValueError("a quaternion of zero length is not a rotation")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rpy_to_matrix(rpy: Sequence[float]) -> npt.NDArray[np.float64]:
    """The 3×3 rotation ``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` of ``(roll, pitch, yaw)``."""
    r, p, y = (float(a) for a in rpy)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_quaternion(R: npt.ArrayLike) -> Quaternion:
    """The unit quaternion ``(x, y, z, w)`` of a rotation matrix, with ``w >= 0``."""
    m = np.asarray(R, dtype=np.float64)[:3, :3]
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w, x = 0.25 * s, (m[2, 1] - m[1, 2]) / s
        y, z = (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x = (m[2, 1] - m[1, 2]) / s, 0.25 * s
        y, z = (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s
        y, z = 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s
        y, z = (m[1, 2] + m[2, 1]) / s, 0.25 * s
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    sign = 1.0 if w >= 0.0 else -1.0
    return (sign * x / norm, sign * y / norm, sign * z / norm, sign * w / norm)


def from_rotation_translation(
    R: npt.ArrayLike, translation: Sequence[float] = (0.0, 0.0, 0.0)
) -> Transform:
    """The transform with rotation ``R`` (3×3) and ``translation`` (m)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=np.float64)
    T[:3, 3] = np.asarray(translation, dtype=np.float64)
    return T


def from_translation_quaternion(
    translation: Sequence[float], q_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0)
) -> Transform:
    """The transform of a translation (m) and a quaternion ``(x, y, z, w)``."""
    return from_rotation_translation(quaternion_to_matrix(q_xyzw), translation)


def from_translation_rpy(
    translation: Sequence[float], rpy: Sequence[float] = (0.0, 0.0, 0.0)
) -> Transform:
    """The transform of a translation (m) and roll-pitch-yaw angles (rad)."""
    return from_rotation_translation(rpy_to_matrix(rpy), translation)


def translation(T: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The translation part of ``T`` (a new array of 3, m)."""
    return np.array(np.asarray(T)[:3, 3], dtype=np.float64)


def to_translation_quaternion(T: npt.ArrayLike) -> tuple[Vector3, Quaternion]:
    """``((x, y, z), (qx, qy, qz, qw))`` of a transform (for messages and files)."""
    array = np.asarray(T, dtype=np.float64)
    t = array[:3, 3]
    return (float(t[0]), float(t[1]), float(t[2])), matrix_to_quaternion(array)


def inverse(T: npt.ArrayLike) -> Transform:
    """``T_b_a`` of ``T_a_b`` (exact for rigid transforms: uses the transpose)."""
    array = np.asarray(T, dtype=np.float64)
    result = np.eye(4)
    R_t = array[:3, :3].T
    result[:3, :3] = R_t
    result[:3, 3] = -R_t @ array[:3, 3]
    return result


def axis_angle_matrix(axis: Sequence[float], angle: float) -> npt.NDArray[np.float64]:
    """The 3×3 rotation by ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    x, y, z = (float(a) for a in axis)
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    return np.array(
        [
            [c + x * x * k, x * y * k - z * s, x * z * k + y * s],
            [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
            [z * x * k - y * s, z * y * k + x * s, c + z * z * k],
        ]
    )


def is_rigid(T: npt.ArrayLike, tolerance: float = 1e-6) -> bool:
    """Whether ``T`` is a proper rigid transform (orthonormal rotation, det +1)."""
    array = np.asarray(T, dtype=np.float64)
    if array.shape != (4, 4) or not np.all(np.isfinite(array)):
        return False
    R = array[:3, :3]
    return bool(
        np.allclose(R @ R.T, np.eye(3), atol=tolerance)
        and abs(np.linalg.det(R) - 1.0) < tolerance
        and np.allclose(array[3], (0.0, 0.0, 0.0, 1.0), atol=tolerance)
    )
