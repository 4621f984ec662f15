"""Pose arithmetic of the workspace term, into preallocated arrays.

- :func:`rotation_log` / :func:`rotation_exp`: rotation matrix ↔ rotation vector
  (axis × angle, rad).
- :class:`PoseWork`: the corrected end-effector target and the 6-vector pose error,
  with its own scratch arrays so nothing is allocated per call.

A *correction* moves the plan's end-effector pose ``T_plan`` to where it must be
given what was measured: ``T_corrected = C_left · T_plan · C_right``. ``C_left`` is a
displacement in world coordinates (an object found away from where the plan assumed
it: ``T_world_object_measured · T_world_object_planned⁻¹``); ``C_right`` one in the
end effector's own coordinates (a grasped object held off the plan's grasp:
``T_ee_object_planned · T_ee_object_measured⁻¹``). The target blends from
``T_plan`` (s = 0) to ``T_corrected`` (s = 1): positions linearly, rotations along the
geodesic. Units: m, rad.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

_SMALL_ANGLE = 1e-9
_NEAR_PI = 1e-6


def rotation_log(R: FloatArray, out: FloatArray) -> FloatArray:
    """The rotation vector ``w`` (3,) with ``exp([w]×) = R``, written into ``out``."""
    r00, r11, r22 = float(R[0, 0]), float(R[1, 1]), float(R[2, 2])
    cos_angle = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    angle = math.acos(cos_angle)
    x = float(R[2, 1]) - float(R[1, 2])
    y = float(R[0, 2]) - float(R[2, 0])
    z = float(R[1, 0]) - float(R[0, 1])
    if angle < _SMALL_ANGLE:
        out[0], out[1], out[2] = 0.5 * x, 0.5 * y, 0.5 * z
    elif math.pi - angle < _NEAR_PI:
        # R ≈ 2 a aᵀ - I: the axis from the largest diagonal entry (sign from R - Rᵀ).
        diagonal = (r00, r11, r22)
        i = diagonal.index(max(diagonal))
        j, k = (i + 1) % 3, (i + 2) % 3
        a_i = math.sqrt(max(0.0, 0.5 * (diagonal[i] + 1.0)))
        axis = [0.0, 0.0, 0.0]
        axis[i] = a_i
        axis[j] = 0.25 * (float(R[i, j]) + float(R[j, i])) / a_i
        axis[k] = 0.25 * (float(R[i, k]) + float(R[k, i])) / a_i
        sign = -1.0 if axis[0] * x + axis[1] * y + axis[2] * z < 0.0 else 1.0
        out[0], out[1], out[2] = (sign * angle * a for a in axis)
    else:
        scale = angle / (2.0 * math.sin(angle))
        out[0], out[1], out[2] = scale * x, scale * y, scale * z
    return out


def rotation_exp(w: FloatArray, out: FloatArray) -> FloatArray:
    """The rotation matrix (3×3) of rotation vector ``w``, written into ``out``."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < _SMALL_ANGLE:
        a, b = 1.0, 0.5
    else:
        a, b = math.sin(angle) / angle, (1.0 - math.cos(angle)) / (angle * angle)
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[2, 2] = 1.0 - b * (x * x + y * y)
    out[0, 1], out[1, 0] = b * x * y - a * z, b * x * y + a * z
    out[0, 2], out[2, 0] = b * x * z + a * y, b * x * z - a * y
    out[1, 2], out[2, 1] = b * y * z - a * x, b * y * z + a * x
    return out


class PoseWork:
    """Scratch space for the target and error of one end effector."""

    def __init__(self) -> None:
        self._corrected = np.eye(4)
        self._half = np.eye(4)
        self._relative = np.zeros((3, 3))
        self._rotation = np.zeros((3, 3))
        self._vector = np.zeros(3)
        self._corrected_rotation = self._corrected[:3, :3]
        self._corrected_position = self._corrected[:3, 3]

    def corrected_target(
        self,
        T_plan: FloatArray,
        C_left: FloatArray,
        C_right: FloatArray,
        s: float,
        out: FloatArray,
    ) -> FloatArray:
        """``out`` = the blend at ``s`` ∈ [0, 1] from ``T_plan`` to ``C_left·T_plan·C_right``."""
        np.matmul(C_left, T_plan, out=self._half)
        np.matmul(self._half, C_right, out=self._corrected)
        if s >= 1.0:
            np.copyto(out, self._corrected)
            return out
        if s <= 0.0:
            np.copyto(out, T_plan)
            return out
        R_plan = T_plan[:3, :3]
        # Position: linear. Rotation: R_plan · exp(s · log(R_planᵀ · R_corrected)).
        np.matmul(R_plan.T, self._corrected_rotation, out=self._relative)
        rotation_log(self._relative, self._vector)
        np.multiply(self._vector, s, out=self._vector)
        rotation_exp(self._vector, self._rotation)
        np.matmul(R_plan, self._rotation, out=out[:3, :3])
        np.subtract(self._corrected_position, T_plan[:3, 3], out=self._vector)
        np.multiply(self._vector, s, out=self._vector)
        np.add(T_plan[:3, 3], self._vector, out=out[:3, 3])
        out[3, 0] = out[3, 1] = out[3, 2] = 0.0
        out[3, 3] = 1.0
        return out

    def error(self, T_target: FloatArray, T: FloatArray, out: FloatArray) -> FloatArray:
        """``out`` (6,) = [p_target - p; log(R_target · Rᵀ)]: the twist (world axes) that
        moves pose ``T`` onto ``T_target`` in unit time."""
        np.subtract(T_target[:3, 3], T[:3, 3], out=out[:3])
        np.matmul(T_target[:3, :3], T[:3, :3].T, out=self._relative)
        rotation_log(self._relative, out[3:])
        return out
