"""Small helpers that grasp-from-above semantics share: hand poses pointing down, poses
raised in the world, the difference of two yaw angles, and one refinement failure made of
several (every grasp or placement candidate that was tried)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from tmkit.semantics.errors import RefinementError
from tmkit.semantics.queries import transform

FloatArray = npt.NDArray[np.float64]


def top_down(position: Sequence[float], yaw: float) -> FloatArray:
    """The hand at ``position`` (m, world) with its z axis down and its x axis at ``yaw``
    (rad)."""
    return transform(position, rpy=(math.pi, 0.0, yaw))


def raised(T: npt.ArrayLike, height: float) -> FloatArray:
    """The pose ``T`` moved up by ``height`` m along the world's z axis (a copy)."""
    moved = np.array(T, dtype=np.float64)
    moved[2, 3] += height
    return moved


def angle_between(a: float, b: float) -> float:
    """The smallest difference between two angles, rad (0..π)."""
    return abs(math.remainder(a - b, 2.0 * math.pi))


def failed(what: str, failures: Sequence[RefinementError]) -> RefinementError:
    """One failure for ``what`` from the attempts' ``failures``: their reasons joined,
    their colliding frames together (for the collision constraint)."""
    frames = tuple(pair for f in failures for pair in f.colliding_frames)
    reasons = "; ".join(f.message for f in failures)
    return RefinementError(f"{what}: {reasons}", colliding_frames=frames)
