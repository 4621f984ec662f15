"""Frames of the scene graph: a name, a parent, a fixed transform, an optional joint,
geometry and inertia.

A frame's pose relative to its parent is ``T_parent_frame @ M(value)`` where ``M`` is
the joint motion (identity for a fixed frame; a rotation about ``axis`` by ``value``
rad for a revolute joint; a translation along ``axis`` by ``value`` m for a prismatic
one) and ``value = multiplier * q[variable] + offset`` (mimic joints share the variable
of the joint they follow).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace

import numpy as np

from tmkit.errors import SourceLocation
from tmkit.scene.geometry import Geometry
from tmkit.scene.transforms import Transform, axis_angle_matrix, frozen


class JointKind(enum.IntEnum):
    """Joint types (the values of ``tmkit_interfaces/Frame.joint_type``)."""

    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2


@dataclass(frozen=True)
class Limits:
    """Limits of a joint value: position ``lower``..``upper`` (rad or m; ±inf when
    unbounded), ``velocity`` (rad/s or m/s) and ``effort`` (N·m or N); ``None`` when
    unknown."""

    lower: float = -math.inf
    upper: float = math.inf
    velocity: float | None = None
    effort: float | None = None

    @property
    def bounded(self) -> bool:
        """Whether both position limits are finite."""
        return math.isfinite(self.lower) and math.isfinite(self.upper)


@dataclass(frozen=True)
class Joint:
    """The joint of a moving frame. ``axis`` is a unit vector in the frame's coordinates."""

    kind: JointKind
    axis: tuple[float, float, float]
    variable: str
    multiplier: float = 1.0
    offset: float = 0.0
    limits: Limits | None = None


@dataclass(frozen=True, eq=False)
class Inertial:
    """Mass (kg) and rotational inertia (kg·m², about the centre of mass, in the axes of
    ``T_frame_inertial``; ``inertia`` = ixx, ixy, ixz, iyy, iyz, izz)."""

    mass: float
    T_frame_inertial: Transform
    inertia: tuple[float, float, float, float, float, float]

    def __post_init__(self) -> None:
        if self.T_frame_inertial.flags.writeable:
            object.__setattr__(self, "T_frame_inertial", frozen(self.T_frame_inertial))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Inertial):
            return NotImplemented
        return (
            self.mass == other.mass
            and self.inertia == other.inertia
            and np.array_equal(self.T_frame_inertial, other.T_frame_inertial)
        )

    def __hash__(self) -> int:
        return hash((self.mass, self.inertia))


@dataclass(frozen=True, eq=False)
class Frame:
    """One frame (node) of the scene graph.

    ``T_parent_frame`` is the pose in the parent at joint value 0 (read-only 4×4).
    ``origin`` says where the frame was defined (for error messages; not part of the
    value's equality).
    """

    name: str
    parent: str
    T_parent_frame: Transform = field(default_factory=lambda: frozen(np.eye(4)))
    joint: Joint | None = None
    geometry: tuple[Geometry, ...] = ()
    inertial: Inertial | None = None
    origin: SourceLocation | None = None

    def __post_init__(self) -> None:
        if self.T_parent_frame.flags.writeable:
            object.__setattr__(self, "T_parent_frame", frozen(self.T_parent_frame))

    @property
    def is_fixed(self) -> bool:
        """Whether the frame has no joint (its pose in its parent never changes)."""
        return self.joint is None

    @property
    def types(self) -> frozenset[str]:
        """The union of the type sets of the frame's geometry."""
        result: frozenset[str] = frozenset()
        for geometry in self.geometry:
            result |= geometry.types
        return result

    def isa(self, type_name: str) -> bool:
        """Whether any of the frame's geometry has ``type_name`` in its type set."""
        return any(type_name in geometry.types for geometry in self.geometry)

    @property
    def collision_geometry(self) -> tuple[Geometry, ...]:
        return tuple(g for g in self.geometry if g.collision)

    @property
    def visual_geometry(self) -> tuple[Geometry, ...]:
        return tuple(g for g in self.geometry if g.visual)

    def moved(self, parent: str, T_parent_frame: Transform) -> Frame:
        """This frame under another parent (geometry and the rest shared)."""
        return replace(self, parent=parent, T_parent_frame=frozen(T_parent_frame))

    def _key(self) -> tuple[object, ...]:
        return (self.name, self.parent, self.joint, self.geometry, self.inertial)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Frame):
            return NotImplemented
        return self is other or (
            self._key() == other._key()
            and np.array_equal(self.T_parent_frame, other.T_parent_frame)
        )

    def __hash__(self) -> int:
        return hash((self.name, self.parent))


def local_transform(frame: Frame, variable_value: float = 0.0) -> Transform:
    """``T_parent_frame`` of ``frame`` moved by its joint when its variable has
    ``variable_value`` (rad or m); the fixed transform itself for a fixed frame."""
    joint = frame.joint
    if joint is None:
        return frame.T_parent_frame
    value = joint.multiplier * variable_value + joint.offset
    motion = np.eye(4)
    if joint.kind == JointKind.REVOLUTE:
        motion[:3, :3] = axis_angle_matrix(joint.axis, value)
    else:
        motion[:3, 3] = np.asarray(joint.axis, dtype=np.float64) * value
    return frame.T_parent_frame @ motion
