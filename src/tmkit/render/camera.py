"""A camera that keeps the whole run in view, as tightly as it can: the overview camera's
direction, placed for the picture's aspect so that every drawn geometry of every given
state is in the picture.

The simulation places its overview camera over the box of the scene at its start state,
for a 4:3 image. A run moves the arms and objects elsewhere, and a box fits loosely around
a robot with outstretched arms. Here the camera looks along a fixed direction (the
simulation's, from the front left, above) and is placed by the points themselves: the
corners of each drawn geometry's bounding box (MuJoCo groups 0 and 2, not the floor plane)
at each state. In the camera's axes (right ``u``, up ``v``, back ``w``), a point is in view
of a camera at ``(cu, cv, s)`` when ``|u − cu| ≤ tan_x (s − w)`` and ``|v − cv| ≤ tan_y (s −
w)``; for each axis the smallest ``s`` and its shift have a closed form (the two extreme
lines meet), and the camera takes the larger ``s`` of the two. Positions in m, root frame.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.render.errors import RenderError
from tmkit.scene.transforms import matrix_to_quaternion
from tmkit.sim.camera import DEFAULT_DIRECTION, look_at
from tmkit.sim.mjcf import GROUP_BOTH, GROUP_VISUAL

FloatArray = npt.NDArray[np.float64]

_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
#: Nearest distance (m) of any point in front of the camera.
NEAR = 0.05


def drawn_points(model: Any, qpos_sets: Iterable[FloatArray]) -> FloatArray:
    """The corners (m, p × 3) of the bounding boxes of every drawn geometry of the MuJoCo
    ``model`` at each of ``qpos_sets``."""
    import mujoco

    groups = np.asarray(model.geom_group)
    drawn = ((groups == GROUP_BOTH) | (groups == GROUP_VISUAL)) & (
        np.asarray(model.geom_type) != mujoco.mjtGeom.mjGEOM_PLANE
    )
    index = np.flatnonzero(drawn)
    if index.size == 0:
        raise RenderError("the scene draws nothing", expected="a scene with visual geometry")
    aabb = np.asarray(model.geom_aabb)[index]
    local = aabb[:, None, :3] + _CORNERS[None, :, :] * aabb[:, None, 3:]  # (g, 8, 3)
    data = mujoco.MjData(model)
    points = []
    for qpos in qpos_sets:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        R = np.asarray(data.geom_xmat)[index].reshape(-1, 3, 3)
        world = np.einsum("gij,gkj->gki", R, local) + np.asarray(data.geom_xpos)[index][:, None]
        points.append(world.reshape(-1, 3))
    if not points:
        raise RenderError("no states to fit the camera to", expected="at least one state")
    return np.concatenate(points)


def fitted_view(
    points: FloatArray,
    fovy_deg: float,
    width: int,
    height: int,
    direction: Sequence[float] = DEFAULT_DIRECTION,
    margin: float = 1.05,
) -> tuple[FloatArray, FloatArray]:
    """The eye position (m) and orientation (MuJoCo's ``w x y z`` quaternion) of a camera
    looking along ``-direction`` with vertical field of view ``fovy_deg`` that shows every
    one of ``points`` in a ``width`` × ``height`` picture, ``margin`` times the tightest."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(direction, dtype=np.float64)
    R = look_at(d, np.zeros(3))  # columns: right, up, back
    u, v, w = p @ R[:, 0], p @ R[:, 1], p @ R[:, 2]
    tan_y = math.tan(math.radians(fovy_deg) / 2.0) / margin
    tan_x = tan_y * width / height

    def axis(coordinate: FloatArray, tan: float) -> tuple[float, float]:
        a = float(np.max(w + coordinate / tan))
        b = float(np.max(w - coordinate / tan))
        return (a + b) / 2.0, tan * (a - b) / 2.0  # distance along back, shift

    s_u, cu = axis(u, tan_x)
    s_v, cv = axis(v, tan_y)
    s = max(s_u, s_v, float(np.max(w)) + NEAR)
    eye = cu * R[:, 0] + cv * R[:, 1] + s * R[:, 2]
    qx, qy, qz, qw = matrix_to_quaternion(R)
    return eye, np.array([qw, qx, qy, qz])
