"""Geometry attached to scene frames: shapes, appearance, flags and type sets.

All values are immutable and shared freely between scene graphs: a reparent or any
other change of the graph never copies a :class:`Geometry` or a mesh's vertex data.
Lengths in m; colours are linear r, g, b in 0..1.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from tmkit.scene.transforms import Transform, frozen


class ShapeKind(enum.IntEnum):
    """Shape kinds (the values of ``tmkit_interfaces/Geometry.shape``)."""

    BOX = 0
    SPHERE = 1
    CYLINDER = 2
    CONE = 3
    GRID = 4
    MESH = 5


@dataclass(frozen=True)
class Box:
    """A box centred on its frame; ``dimension`` are the full edge lengths x, y, z (m)."""

    dimension: tuple[float, float, float]
    kind: ClassVar[ShapeKind] = ShapeKind.BOX

    @property
    def dimensions(self) -> tuple[float, ...]:
        return self.dimension


@dataclass(frozen=True)
class Sphere:
    """A sphere centred on its frame (m)."""

    radius: float
    kind: ClassVar[ShapeKind] = ShapeKind.SPHERE

    @property
    def dimensions(self) -> tuple[float, ...]:
        return (self.radius,)


@dataclass(frozen=True)
class Cylinder:
    """A cylinder along z, centred on its frame (height, radius in m)."""

    height: float
    radius: float
    kind: ClassVar[ShapeKind] = ShapeKind.CYLINDER

    @property
    def dimensions(self) -> tuple[float, ...]:
        return (self.height, self.radius)


@dataclass(frozen=True)
class Cone:
    """A (truncated) cone along z from z = 0 (``start_radius``) to ``height`` (m)."""

    height: float
    start_radius: float
    end_radius: float
    kind: ClassVar[ShapeKind] = ShapeKind.CONE

    @property
    def dimensions(self) -> tuple[float, ...]:
        return (self.height, self.start_radius, self.end_radius)


@dataclass(frozen=True)
class Grid:
    """A plate of ``dimension`` x × y (m), ``thickness`` thick, drawn as cells of ``delta``.

    It collides as a box of x × y × thickness centred on its frame.
    """

    dimension: tuple[float, float]
    delta: tuple[float, float]
    thickness: float
    kind: ClassVar[ShapeKind] = ShapeKind.GRID

    @property
    def dimensions(self) -> tuple[float, ...]:
        return (*self.dimension, *self.delta, self.thickness)


@dataclass(frozen=True, eq=False)
class MeshData:
    """Triangles of a mesh: ``vertices`` (n × 3 float32, m, before scaling) and
    ``triangles`` (m × 3 uint32 vertex indices). Both arrays are read-only; a compiled
    scene's are views of the memory-mapped file. ``sha256`` is the hex digest of the
    source mesh file (a cache key), or of the arrays when there was no file.
    """

    vertices: npt.NDArray[np.float32]
    triangles: npt.NDArray[np.uint32]
    sha256: str

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MeshData):
            return NotImplemented
        return self is other or (
            self.sha256 == other.sha256
            and np.array_equal(self.vertices, other.vertices)
            and np.array_equal(self.triangles, other.triangles)
        )

    def __hash__(self) -> int:
        return hash(self.sha256)

    def __repr__(self) -> str:
        return (
            f"MeshData({len(self.vertices)} vertices, {len(self.triangles)} triangles, "
            f"sha256={self.sha256[:12]}...)"
        )


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh. ``uri`` is as written in the source (``package://``, ``file://``
    or a path); ``path`` is the file it resolved to (may not exist on another machine
    for a compiled scene); ``scale`` multiplies x, y, z. ``data`` holds the triangles,
    or ``None`` when the scene was loaded without meshes.
    """

    uri: str
    path: str
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    data: MeshData | None = field(default=None, compare=True)
    kind: ClassVar[ShapeKind] = ShapeKind.MESH

    @property
    def dimensions(self) -> tuple[float, ...]:
        return ()


Shape = Box | Sphere | Cylinder | Cone | Grid | Mesh

DEFAULT_COLOR = (0.5, 0.5, 0.5)


@dataclass(frozen=True, eq=False)
class Geometry:
    """One piece of geometry of a frame.

    ``T_frame_geometry`` places the shape in its frame (a read-only 4×4). ``visual``:
    drawn; ``collision``: used in collision checking. ``types`` is the type set (the
    classes the geometry ``isa``, e.g. ``moveable``, ``surface``) that domain semantics
    query.
    """

    shape: Shape
    T_frame_geometry: Transform = field(default_factory=lambda: frozen(np.eye(4)))
    color: tuple[float, float, float] = DEFAULT_COLOR
    alpha: float = 1.0
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    visual: bool = True
    collision: bool = True
    no_shadow: bool = False
    types: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        if self.T_frame_geometry.flags.writeable:
            object.__setattr__(self, "T_frame_geometry", frozen(self.T_frame_geometry))

    def isa(self, type_name: str) -> bool:
        """Whether ``type_name`` is in the geometry's type set."""
        return type_name in self.types

    def _key(self) -> tuple[object, ...]:
        return (
            self.shape,
            self.color,
            self.alpha,
            self.specular,
            self.visual,
            self.collision,
            self.no_shadow,
            self.types,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Geometry):
            return NotImplemented
        return self is other or (
            self._key() == other._key()
            and np.array_equal(self.T_frame_geometry, other.T_frame_geometry)
        )

    def __hash__(self) -> int:
        return hash(self._key())
