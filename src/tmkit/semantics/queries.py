"""Queries on scenes and fragments: where frames are, and which frames have a type.

Poses are 4×4 transforms (``T_a_b`` maps frame-b coordinates to frame a), new writable
arrays the caller may change; lengths in m, angles in rad. A query about a frame the
scene does not have raises :class:`~tmkit.semantics.errors.SemanticsError` naming the
frames it has.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from tmkit.errors import TmkitError, one_of
from tmkit.scene.config import Configuration
from tmkit.scene.frame import Frame
from tmkit.scene.geometry import Box
from tmkit.scene.graph import SceneGraph
from tmkit.scene.transforms import from_rotation_translation, inverse, rpy_to_matrix
from tmkit.semantics.errors import SemanticsError
from tmkit.semantics.fragment import Fragment

Where = Fragment | SceneGraph


def _state(where: Where, config: Configuration | None) -> tuple[SceneGraph, Configuration | None]:
    if isinstance(where, Fragment):
        return where.final_scene, where.final_config if config is None else config
    return where, config


def tf_abs(
    where: Where, frame: str, config: Configuration | None = None
) -> npt.NDArray[np.float64]:
    """``T_world_frame`` at the end of a fragment (or in a scene at ``config``)."""
    scene, q = _state(where, config)
    try:
        return np.array(scene.T_world(scene.require(frame), q))
    except TmkitError as error:
        raise SemanticsError(f"tf_abs: {error.message}", expected=error.expected) from None


def tf_rel(
    where: Where, parent: str, child: str, config: Configuration | None = None
) -> npt.NDArray[np.float64]:
    """``T_parent_child``: the pose of ``child`` in ``parent``."""
    scene, q = _state(where, config)
    try:
        return np.array(scene.T_relative(parent, scene.require(child), q))
    except TmkitError as error:
        raise SemanticsError(f"tf_rel: {error.message}", expected=error.expected) from None


def frames_of_type(where: Where, type_name: str) -> tuple[Frame, ...]:
    """The frames whose geometry has ``type_name`` in its type set (``moveable``,
    ``surface``, ...), parents first."""
    scene, _ = _state(where, None)
    return scene.frames_of_type(type_name)


def frame(where: Where, name: str) -> Frame:
    """The frame called ``name``."""
    scene, _ = _state(where, None)
    found = scene.get(name)
    if found is None:
        raise SemanticsError(f"unknown frame '{name}'", expected=one_of(scene.names()))
    return found


def box_of(frame: Frame) -> Box | None:
    """The box of the frame's first collision geometry, if it is one."""
    for geometry in frame.collision_geometry:
        if isinstance(geometry.shape, Box):
            return geometry.shape
        return None
    return None


def transform(
    translation: Sequence[float] = (0.0, 0.0, 0.0),
    rpy: Sequence[float] = (0.0, 0.0, 0.0),
) -> npt.NDArray[np.float64]:
    """The transform of a translation (m) and roll-pitch-yaw angles (rad, R = Rz Ry Rx)."""
    return from_rotation_translation(rpy_to_matrix(rpy), translation)


def inverse_of(T: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``T_b_a`` of ``T_a_b``."""
    return np.array(inverse(T))


def yaw_of(T: npt.ArrayLike) -> float:
    """The rotation about the world z axis of a pose's x axis (rad, in (-π, π])."""
    R = np.asarray(T, dtype=np.float64)[:3, :3]
    return float(np.arctan2(R[1, 0], R[0, 0]))
