"""Workspace goals: where the tip frame of a chain should be.

A :class:`PoseGoal` asks for ``T_world_tip`` within tolerances, with one of three kinds
of orientation constraint (:class:`Orientation`):

- ``FULL``: position and orientation (rotation error: the angle of ``R_goal R_tipᵀ``);
- ``ABOUT_Z``: position, and the tip's z axis along the goal's z axis, any rotation about
  it (for symmetric objects: a block or a glass grasped from above);
- ``POSITION``: position only.

Units: m and rad.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.motion.errors import MotionError

FloatArray = npt.NDArray[np.float64]

#: Default tolerances of a pose goal: 1 mm and 0.01 rad (0.57°).
POSITION_TOLERANCE = 1e-3
ROTATION_TOLERANCE = 1e-2


class Orientation(enum.Enum):
    FULL = "full"
    ABOUT_Z = "about_z"
    POSITION = "position"


@dataclass(frozen=True, eq=False)
class PoseGoal:
    """The tip frame at ``T_world_tip`` (4×4), within ``position_tolerance`` (m) and, as
    ``orientation`` says, ``rotation_tolerance`` (rad)."""

    T_world_tip: FloatArray
    orientation: Orientation = Orientation.FULL
    position_tolerance: float = POSITION_TOLERANCE
    rotation_tolerance: float = ROTATION_TOLERANCE

    def __post_init__(self) -> None:
        T = np.array(self.T_world_tip, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise MotionError(
                f"a pose goal needs a finite 4×4 transform, got shape {T.shape}",
                expected="T_world_tip as a 4×4 homogeneous matrix",
            )
        R = T[:3, :3]
        if not (
            np.allclose(R.T @ R, np.eye(3), atol=1e-6)
            and abs(np.linalg.det(R) - 1.0) < 1e-6
            and np.allclose(T[3], [0.0, 0.0, 0.0, 1.0])
        ):
            raise MotionError(
                "a pose goal's transform is not a rigid motion",
                expected="an orthonormal rotation with determinant 1 and last row 0 0 0 1",
            )
        if not isinstance(self.orientation, Orientation):
            raise MotionError(
                f"pose goal orientation is {self.orientation!r}",
                expected="one of: " + ", ".join(o.name for o in Orientation),
            )
        for name in ("position_tolerance", "rotation_tolerance"):
            value = getattr(self, name)
            if not (isinstance(value, float | int) and math.isfinite(value) and value > 0.0):
                raise MotionError(f"pose goal {name} is {value!r}", expected="a number > 0")
        T.setflags(write=False)
        object.__setattr__(self, "T_world_tip", T)

    @property
    def position(self) -> FloatArray:
        return self.T_world_tip[:3, 3]

    def errors(self, T_world_tip: npt.ArrayLike) -> tuple[float, float]:
        """(position error m, rotation error rad; 0 for ``POSITION`` goals) of a tip pose."""
        T = np.asarray(T_world_tip, dtype=np.float64)
        position_error = float(np.linalg.norm(self.position - T[:3, 3]))
        return position_error, self.rotation_error(T[:3, :3])

    def rotation_error(self, R_world_tip: FloatArray) -> float:
        R_goal = self.T_world_tip[:3, :3]
        if self.orientation is Orientation.POSITION:
            return 0.0
        if self.orientation is Orientation.ABOUT_Z:
            cosine = float(np.dot(R_goal[:, 2], R_world_tip[:, 2]))
            return math.acos(max(-1.0, min(1.0, cosine)))
        cosine = (float(np.trace(R_goal @ R_world_tip.T)) - 1.0) / 2.0
        return math.acos(max(-1.0, min(1.0, cosine)))

    def satisfied_by(self, T_world_tip: npt.ArrayLike) -> bool:
        """Whether a tip pose meets the goal within its tolerances."""
        position_error, rotation_error = self.errors(T_world_tip)
        return (
            position_error <= self.position_tolerance and rotation_error <= self.rotation_tolerance
        )


def pose_goal(
    goal: PoseGoal | npt.ArrayLike, orientation: Orientation = Orientation.FULL
) -> PoseGoal:
    """``goal`` itself, or a :class:`PoseGoal` of a 4×4 transform with default tolerances."""
    if isinstance(goal, PoseGoal):
        return goal
    return PoseGoal(np.asarray(goal, dtype=np.float64), orientation)
