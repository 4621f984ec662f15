"""Scene access for the original TMKit's semantics scripts.

The original scripts read scenes the way its Python bindings exposed them: ``scene[name]``
gives a frame (a missing one raises ``NameError``); a frame has ``.name``, ``.parent``,
``.collision`` and ``.geometry`` (lists of geometry), each geometry a ``.shape`` with
``.dimension`` (boxes), ``.radius`` and ``.height``; and every one of these is also
indexable by key (``frame['name']``, ``frame['geometry']``, ``geom['shape']``). These
read-only views give exactly that over a :class:`~tmkit.scene.graph.SceneGraph`.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from tmkit.scene.frame import Frame
from tmkit.scene.geometry import Box, Cone, Cylinder, Geometry, Grid, Mesh, Shape, Sphere
from tmkit.scene.graph import SceneGraph

_SHAPE_KINDS: tuple[tuple[type, str], ...] = (
    (Box, "box"),
    (Sphere, "sphere"),
    (Cylinder, "cylinder"),
    (Cone, "cone"),
    (Grid, "grid"),
    (Mesh, "mesh"),
)


class _Keyed:
    """Attributes readable as keys too: ``view['name']`` is ``view.name``."""

    _keys: tuple[str, ...] = ()

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys:
            raise KeyError(key)
        return getattr(self, key)

    def __contains__(self, key: object) -> bool:
        return key in self._keys

    def keys(self) -> tuple[str, ...]:
        return self._keys


class ShapeView(_Keyed):
    _keys = ("kind", "dimension", "radius", "height", "start_radius", "end_radius")

    def __init__(self, shape: Shape) -> None:
        self.shape = shape
        self.kind = next(name for cls, name in _SHAPE_KINDS if isinstance(shape, cls))

    @property
    def dimension(self) -> list[float] | None:
        if isinstance(self.shape, Box):
            return list(self.shape.dimension)
        if isinstance(self.shape, Grid):
            return [*self.shape.dimension, self.shape.thickness]
        return None

    @property
    def radius(self) -> float | None:
        return getattr(self.shape, "radius", None)

    @property
    def height(self) -> float | None:
        return getattr(self.shape, "height", None)

    @property
    def start_radius(self) -> float | None:
        return getattr(self.shape, "start_radius", None)

    @property
    def end_radius(self) -> float | None:
        return getattr(self.shape, "end_radius", None)

    def __repr__(self) -> str:
        return f"<shape {self.kind}>"


class GeometryView(_Keyed):
    _keys = ("shape", "type", "types", "collision", "visual", "color", "alpha")

    def __init__(self, geometry: Geometry) -> None:
        self.geometry = geometry
        self.shape = ShapeView(geometry.shape)
        self.types = sorted(geometry.types)
        self.type = self.types
        self.collision = geometry.collision
        self.visual = geometry.visual
        self.color = list(geometry.color)
        self.alpha = geometry.alpha

    def isa(self, type_name: str) -> bool:
        return self.geometry.isa(type_name)


class FrameView(_Keyed):
    _keys = ("name", "parent", "geometry", "collision", "visual", "type", "tf")

    def __init__(self, frame: Frame) -> None:
        self.frame = frame
        self.name = frame.name
        self.parent = frame.parent

    @property
    def geometry(self) -> list[GeometryView]:
        return [GeometryView(g) for g in self.frame.geometry]

    @property
    def collision(self) -> list[GeometryView]:
        return [GeometryView(g) for g in self.frame.collision_geometry]

    @property
    def visual(self) -> list[GeometryView]:
        return [GeometryView(g) for g in self.frame.visual_geometry]

    @property
    def type(self) -> str:
        return "fixed" if self.frame.joint is None else self.frame.joint.kind.name.lower()

    @property
    def tf(self) -> np.ndarray:
        return np.array(self.frame.T_parent_frame)

    def isa(self, type_name: str) -> bool:
        return self.frame.isa(type_name)

    def __repr__(self) -> str:
        return f"<frame {self.name}>"


class SceneView:
    """A scene graph as the original scripts index it (``scene[name]``)."""

    def __init__(self, graph: SceneGraph) -> None:
        self.graph = graph

    def __getitem__(self, name: str) -> FrameView:
        frame = self.graph.get(name)
        if frame is None:
            raise NameError(f"no frame named '{name}' in the scene")
        return FrameView(frame)

    def __contains__(self, name: object) -> bool:
        return name in self.graph

    def __iter__(self) -> Iterator[FrameView]:
        return (FrameView(f) for f in self.graph.frames())

    def __len__(self) -> int:
        return len(self.graph)

    @property
    def root(self) -> str:
        return self.graph.root

    def __repr__(self) -> str:
        return f"<scene of {len(self.graph)} frames>"


class ChainView:
    """The sub-scene graph of a chain (``aa.scene_chain``): what ``tm.op_motion`` moves."""

    def __init__(self, graph: SceneGraph, root: str, tip: str) -> None:
        self.graph = graph
        self.root = root or graph.root
        self.tip = tip

    def __repr__(self) -> str:
        return f"<chain {self.root} -> {self.tip}>"


def graph_of(scene: object) -> SceneGraph:
    """The scene graph behind a view, a chain, a plan's scene, or a graph itself."""
    if isinstance(scene, SceneGraph):
        return scene
    if isinstance(scene, SceneView | ChainView):
        return scene.graph
    raise TypeError(f"expected a scene, got {type(scene).__name__}")


def frame_of(frame: object) -> Frame:
    if isinstance(frame, FrameView):
        return frame.frame
    if isinstance(frame, Frame):
        return frame
    raise TypeError(f"expected a frame, got {type(frame).__name__}")


def shape_of(shape: object) -> Shape:
    if isinstance(shape, ShapeView):
        return shape.shape
    if isinstance(shape, GeometryView):
        return shape.shape.shape
    if isinstance(shape, Box | Sphere | Cylinder | Cone | Grid | Mesh):
        return shape
    raise TypeError(f"expected a shape, got {type(shape).__name__}")
