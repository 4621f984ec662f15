"""The frames of a compiled scene by name, each built from the mapped tables on first use.

A :class:`FrameTable` is the read-only mapping name → :class:`~tmkit.scene.frame.Frame`
that a loaded graph's frame map starts from (:meth:`tmkit.scene.pmap.PMap.over`).
Loading a compiled scene then builds no frame, geometry, shape or mesh object: each
frame is built the first time anyone asks for it (with its geometry, and the meshes
it uses, shared with every other frame that uses them) and kept, so a frame's object
is the same for every caller and every graph derived from the loaded one. A graph
iterated whole (kinematics, collision, rendering) builds every frame once, as an
eager load would have.

Every index the builder follows was range-checked when the file was loaded
(:mod:`tmkit.scene.compiled_reader`), so building a frame cannot fail. Values are
assembled as ``object.__new__(cls)`` plus their ``__dict__``: a compiled file holds only
values its writer took from a checked scene graph (and its checksum proved intact), so
the checks of the normal constructors are not repeated. Transforms and mesh buffers
are read-only views of the map, never copies.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from tmkit.scene import compiled_format as fmt
from tmkit.scene.frame import Frame, Inertial, Joint, JointKind, Limits
from tmkit.scene.geometry import (
    Box,
    Cone,
    Cylinder,
    Geometry,
    Grid,
    Mesh,
    MeshData,
    Shape,
    ShapeKind,
    Sphere,
)

JOINT_KINDS = tuple(JointKind)  # index = stored value
_NO_TYPES: frozenset[str] = frozenset()
_VERTICES = np.dtype((fmt.VERTEX, (3,)))  # one row of a mesh's n × 3 buffers
_TRIANGLES = np.dtype((fmt.INDEX, (3,)))
_new = object.__new__


class FrameTable(Mapping[str, Frame]):
    """The frames of one compiled file (see the module docstring), in file order."""

    def __init__(
        self,
        buffer: Any,
        frames: np.ndarray[Any, Any],
        rows: list[list[int]],
        names: list[str],
        parents: list[str],
        strings: list[str],
        geometry: np.ndarray[Any, Any],
        meshes: np.ndarray[Any, Any],
        types: list[str],
    ) -> None:
        self._buffer = buffer  # the memory map the mesh buffers view
        self._table = frames
        self._rows = rows
        self._names = names
        self._parents = parents
        self._strings = strings
        self._geometry = geometry
        self._mesh_table = meshes
        self._types = types
        self._index = {name: i for i, name in enumerate(names)}
        self._columns: _Columns | None = None  # the tables as Python lists, on first build
        self._built: list[Frame | None] = [None] * len(names)
        self._meshes: list[Mesh | None] = [None] * len(meshes)
        self._data: dict[int, MeshData] = {}
        self._lock = threading.Lock()  # one object per frame, whichever thread builds it

    def __len__(self) -> int:
        return len(self._names)

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> Frame:
        return self.frame(self._index[name])

    def get(self, name: str, default: Any = None) -> Any:
        i = self._index.get(name)
        return default if i is None else self.frame(i)

    def frames(self) -> tuple[Frame, ...]:
        """Every frame, in file order (parents before children)."""
        return tuple(self.frame(i) for i in range(len(self._names)))

    def frame(self, i: int) -> Frame:
        """The frame in row ``i`` of the table, built on first use."""
        frame = self._built[i]
        if frame is None:
            with self._lock:
                frame = self._built[i]
                if frame is None:
                    frame = self._built[i] = self._build(i)
        return frame

    # ------------------------------------------------------------------ building
    def _build(self, i: int) -> Frame:
        row = self._rows[i]
        columns = self._columns
        if columns is None:
            columns = self._columns = _Columns(self._table, self._geometry, self._mesh_table)
        joint = None
        if row[fmt.F_KIND]:
            joint = self._joint(row, columns.joint[i])
        inertial = None
        if row[fmt.F_HAS_INERTIAL]:
            mass, *inertia = columns.inertial[i]
            inertial = _new(Inertial)
            inertial.__dict__.update(
                {"mass": mass, "T_frame_inertial": columns.T_inertial[i], "inertia": tuple(inertia)}
            )
        first, count = row[fmt.F_GEOMETRY_FIRST], row[fmt.F_GEOMETRY_COUNT]
        frame = _new(Frame)
        frame.__dict__.update(
            {
                "name": self._names[i],
                "parent": self._parents[i],
                "T_parent_frame": columns.T[i],
                "joint": joint,
                "geometry": self._geometries(columns, first, count) if count else (),
                "inertial": inertial,
                "origin": None,
            }
        )
        return frame

    def _joint(self, row: list[int], values: list[float]) -> Joint:
        x, y, z, multiplier, offset, lower, upper, velocity, effort = values
        bounds = None
        if row[fmt.F_HAS_LIMITS]:
            bounds = _new(Limits)
            bounds.__dict__.update(
                {
                    "lower": lower,
                    "upper": upper,
                    "velocity": None if math.isnan(velocity) else velocity,
                    "effort": None if math.isnan(effort) else effort,
                }
            )
        joint = _new(Joint)
        joint.__dict__.update(
            {
                "kind": JOINT_KINDS[row[fmt.F_KIND]],
                "axis": (x, y, z),
                "variable": self._strings[row[fmt.F_VARIABLE]],
                "multiplier": multiplier,
                "offset": offset,
                "limits": bounds,
            }
        )
        return joint

    def _geometries(self, columns: _Columns, first: int, count: int) -> tuple[Geometry, ...]:
        end = first + count
        types = self._types
        result = []
        for (kind, visual, collision, no_shadow, mesh, t_first, t_n, _), reals, T in zip(
            columns.g_ints[first:end],
            columns.g_reals[first:end],
            columns.g_T[first:end],
            strict=True,
        ):
            geometry = _new(Geometry)
            geometry.__dict__.update(
                {
                    "shape": self._mesh(columns, mesh) if mesh >= 0 else _primitive(kind, reals),
                    "T_frame_geometry": T,
                    "color": (reals[fmt.R_COLOR], reals[fmt.R_COLOR + 1], reals[fmt.R_COLOR + 2]),
                    "alpha": reals[fmt.R_ALPHA],
                    "specular": tuple(reals[fmt.R_SPECULAR :]),
                    "visual": visual == 1,
                    "collision": collision == 1,
                    "no_shadow": no_shadow == 1,
                    "types": frozenset(types[t_first : t_first + t_n]) if t_n else _NO_TYPES,
                }
            )
            result.append(geometry)
        return tuple(result)

    def _mesh(self, columns: _Columns, i: int) -> Mesh:
        mesh = self._meshes[i]
        if mesh is not None:
            return mesh
        uri, path, sha, has_data, v_off, v_n, t_off, t_n = columns.m_ints[i]
        data = None
        if has_data:
            data = self._data.get(v_off)
            if data is None:
                data = self._data[v_off] = _new(MeshData)
                data.__dict__.update(
                    {
                        "vertices": np.frombuffer(self._buffer, _VERTICES, v_n, v_off),
                        "triangles": np.frombuffer(self._buffer, _TRIANGLES, t_n, t_off),
                        "sha256": self._strings[sha],
                    }
                )
        strings = self._strings
        mesh = self._meshes[i] = _new(Mesh)
        mesh.__dict__.update(
            {
                "uri": strings[uri],
                "path": strings[path],
                "scale": tuple(columns.m_scale[i]),
                "data": data,
            }
        )
        return mesh


class _Columns:
    """The columns a frame's builder reads, as Python lists (one numpy call each,
    made once per file when its first frame is built; transforms stay views)."""

    __slots__ = (
        "T",
        "T_inertial",
        "g_T",
        "g_ints",
        "g_reals",
        "inertial",
        "joint",
        "m_ints",
        "m_scale",
    )

    def __init__(
        self,
        frames: np.ndarray[Any, Any],
        geometry: np.ndarray[Any, Any],
        meshes: np.ndarray[Any, Any],
    ) -> None:
        self.T = list(frames["T"])
        self.joint = frames["joint"].tolist()
        self.inertial = frames["inertial"].tolist()
        self.T_inertial = list(frames["T_inertial"])
        self.g_ints = geometry["ints"].tolist()
        self.g_reals = geometry["reals"].tolist()
        self.g_T = list(geometry["T"])
        self.m_ints = meshes["ints"].tolist()
        self.m_scale = meshes["scale"].tolist()


def _primitive(kind: int, dims: list[float]) -> Shape:
    shape: Shape
    if kind == ShapeKind.BOX:
        shape = _new(Box)
        shape.__dict__["dimension"] = (dims[0], dims[1], dims[2])
    elif kind == ShapeKind.SPHERE:
        shape = _new(Sphere)
        shape.__dict__["radius"] = dims[0]
    elif kind == ShapeKind.CYLINDER:
        shape = _new(Cylinder)
        shape.__dict__.update({"height": dims[0], "radius": dims[1]})
    elif kind == ShapeKind.CONE:
        shape = Cone(dims[0], dims[1], dims[2])
    else:
        shape = Grid((dims[0], dims[1]), (dims[2], dims[3]), dims[4])
    return shape
