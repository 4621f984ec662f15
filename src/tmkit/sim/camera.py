"""Where the overview camera stands: seeing a box of the scene from the front, above.

Pure geometry. A camera looks along its −z axis with +y up (MuJoCo's and OpenGL's
convention); :func:`look_at` gives the rotation of such a camera at ``eye`` looking at
``target``; :func:`overview` places it so that every corner of an axis-aligned box
is in view, looking from ``direction`` (default: from the front
left, above, for a robot facing +x).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from tmkit.sim.errors import SimError

Vector = npt.NDArray[np.float64]

DEFAULT_DIRECTION = (1.6, 1.0, 1.1)
WORLD_UP = np.array([0.0, 0.0, 1.0])


def look_at(eye: npt.ArrayLike, target: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The 3×3 rotation (columns: camera x, y, z in world axes) of a camera at ``eye``
    looking at ``target`` with world +z up."""
    forward = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    length = float(np.linalg.norm(forward))
    if length == 0.0:
        raise SimError("camera eye and target coincide", expected="distinct points")
    forward /= length
    right = np.cross(forward, WORLD_UP)
    if float(np.linalg.norm(right)) < 1e-9:  # looking straight up or down
        right = np.cross(forward, np.array([0.0, 1.0, 0.0]))
    right /= np.linalg.norm(right)
    z = -forward
    up = np.cross(z, right)
    return np.column_stack([right, up, z])


def overview(
    lower: Sequence[float],
    upper: Sequence[float],
    fovy_deg: float = 45.0,
    direction: Sequence[float] = DEFAULT_DIRECTION,
    aspect: float = 4.0 / 3.0,
    margin: float = 1.08,
) -> tuple[Vector, npt.NDArray[np.float64]]:
    """Eye position and rotation of a camera looking at the centre of the box
    ``lower``..``upper`` (m) from ``direction``, just far enough that every corner of the
    box is in view (vertical field of view ``fovy_deg``, width/height ``aspect``)."""
    lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi >= lo):
        raise SimError(f"bad box {lo}..{hi}", expected="3 lower values <= 3 upper values")
    centre = (lo + hi) / 2
    d = np.asarray(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    R = look_at(centre + d, centre)
    right, up, back = R[:, 0], R[:, 1], R[:, 2]
    tan_y = math.tan(math.radians(fovy_deg) / 2) / margin
    tan_x = tan_y * aspect
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T - centre
    # a corner at offset c is in view from distance t along `back` when
    # |c·up| <= tan_y (t - c·back) and |c·right| <= tan_x (t - c·back)
    needed = corners @ back + np.maximum(
        np.abs(corners @ up) / tan_y, np.abs(corners @ right) / tan_x
    )
    distance = max(float(needed.max()), 0.1)
    return centre + distance * back, R
