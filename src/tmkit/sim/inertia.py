"""Mass properties of rigid bodies made of several scene frames.

MuJoCo fuses frames joined by fixed joints into one body; the mass properties of the
fused frames add up. :func:`combine` takes each frame's inertial (mass, centre of mass
frame, rotational inertia about it) placed in the body's coordinates and gives the
body's: total mass, centre of mass, and the inertia tensor about that centre in body
axes (parallel-axis theorem). Units: kg, m, kg·m².
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.scene.frame import Inertial
from tmkit.scene.transforms import Transform

Matrix3 = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class BodyInertia:
    """``mass`` kg, ``com`` (3,) m in body coordinates, ``inertia`` (3, 3) kg·m² about
    the centre of mass in body axes."""

    mass: float
    com: npt.NDArray[np.float64]
    inertia: Matrix3

    @property
    def full_inertia(self) -> tuple[float, float, float, float, float, float]:
        """MuJoCo's ``fullinertia`` order: ixx, iyy, izz, ixy, ixz, iyz."""
        i = self.inertia
        return (
            float(i[0, 0]),
            float(i[1, 1]),
            float(i[2, 2]),
            float(i[0, 1]),
            float(i[0, 2]),
            float(i[1, 2]),
        )


def tensor(inertial: Inertial) -> Matrix3:
    """The symmetric 3×3 tensor of ``inertial.inertia`` (ixx, ixy, ixz, iyy, iyz, izz)."""
    xx, xy, xz, yy, yz, zz = inertial.inertia
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=np.float64)


def combine(parts: Iterable[tuple[Transform, Inertial]]) -> BodyInertia | None:
    """The mass properties of the parts ``(T_body_frame, inertial of the frame)``
    together; ``None`` when their total mass is 0 (no part has mass)."""
    masses: list[float] = []
    centres: list[npt.NDArray[np.float64]] = []
    tensors: list[Matrix3] = []
    for T_body_frame, inertial in parts:
        if not inertial.mass > 0.0:
            continue
        T_body_com = T_body_frame @ inertial.T_frame_inertial
        R = T_body_com[:3, :3]
        masses.append(inertial.mass)
        centres.append(T_body_com[:3, 3].copy())
        tensors.append(R @ tensor(inertial) @ R.T)
    if not masses:
        return None
    mass = float(sum(masses))
    com = sum((m * c for m, c in zip(masses, centres, strict=True)), np.zeros(3)) / mass
    total = np.zeros((3, 3))
    for m, c, inertia in zip(masses, centres, tensors, strict=True):
        d = c - com
        total += inertia + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return BodyInertia(mass, com, 0.5 * (total + total.T))
