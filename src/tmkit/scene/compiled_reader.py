"""Build scene values from the tables of a memory-mapped compiled scene.

The tables are read column by column (one numpy call per column) and the values are
assembled directly: a compiled file holds only values its writer took from a checked
scene graph (and its checksum proved intact), so the checks of the normal
constructors are not repeated. Transforms and mesh buffers are read-only views of the
map, never copies. Every index the reader follows is range-checked first, so a
damaged (or hostile, re-checksummed) file is a :class:`SceneError`, never a crash.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from tmkit.scene import compiled_format as fmt
from tmkit.scene.errors import SceneError
from tmkit.scene.fragment import SceneFragment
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
from tmkit.scene.graph import SceneMetadata

_JOINT_KINDS = tuple(JointKind)  # index = stored value
_NO_TYPES: frozenset[str] = frozenset()
_VERTICES = np.dtype((fmt.VERTEX, (3,)))  # one row of a mesh's n × 3 buffers
_TRIANGLES = np.dtype((fmt.INDEX, (3,)))
# Values are assembled as object.__new__(cls) plus their __dict__ (module docstring).
_new = object.__new__


class MappedScene(Protocol):
    """What the reader needs of a checked memory map."""

    map: Any
    name: str
    tables_offset: int

    def array(self, dtype: np.dtype[Any], offset: int, count: int) -> np.ndarray[Any, Any]: ...

    def error(self, what: str) -> SceneError: ...


@dataclass(frozen=True)
class Tables:
    """The values of one compiled file, and the raw columns the graph builder checks."""

    frames: tuple[Frame, ...]
    names: list[str]
    strings: list[str]
    root: str
    root_id: int
    frame_table: np.ndarray[Any, Any]
    allowed_ids: np.ndarray[Any, Any]  # string ids, two per pair
    metadata: SceneMetadata

    def fragment(self, source: str) -> SceneFragment:
        """The frames and allowed pairs as a fragment (for composition)."""
        strings = self.strings
        names = [strings[i] for i in self.allowed_ids.tolist()]
        pairs = tuple(zip(names[0::2], names[1::2], strict=True))
        return SceneFragment(self.frames, pairs, self.metadata, self.root, source)


def read_tables(mapped: MappedScene) -> Tables:
    """The tables stored in ``mapped``."""
    directory = fmt.DIRECTORY.unpack_from(mapped.map, mapped.tables_offset)
    s_off, s_len, f_off, f_n, g_off, g_n, m_off, m_n, t_off, t_n, a_off, a_n = directory[:12]
    l_off, l_n, d_off, d_len = directory[12:16]
    root_id, sources_first, sources_n, urdfs_first, urdfs_n = directory[16:]
    if s_off + s_len > len(mapped.map) or d_off + d_len > len(mapped.map):
        raise mapped.error("is damaged: a table lies outside the file")
    try:
        strings = mapped.map[s_off : s_off + s_len].decode("utf-8").split("\0")
        description = mapped.map[d_off : d_off + d_len].decode("utf-8")
    except UnicodeDecodeError:
        raise mapped.error("is damaged: its strings are not UTF-8") from None
    frames = mapped.array(fmt.FRAME, f_off, f_n)
    geometry = mapped.array(fmt.GEOMETRY, g_off, g_n)
    meshes = mapped.array(fmt.MESH, m_off, m_n)
    type_ids = mapped.array(fmt.U32, t_off, t_n).tolist()
    allowed = mapped.array(fmt.U32, a_off, 2 * a_n)
    lists = mapped.array(fmt.U32, l_off, l_n).tolist()
    _check_ranges(mapped, frames, geometry, meshes, len(type_ids), len(strings), allowed)
    try:
        types = [strings[i] for i in type_ids]
        built_geometry = _geometries(geometry, _meshes(mapped, meshes, strings), types)
        names = [strings[i] for i in frames["name"].tolist()]
        built_frames = _frames(frames, names, strings, built_geometry)
        metadata = SceneMetadata(
            sources=tuple(strings[i] for i in lists[sources_first : sources_first + sources_n]),
            robot_description=description,
            urdf_paths=tuple(strings[i] for i in lists[urdfs_first : urdfs_first + urdfs_n]),
        )
        root = strings[root_id]
    except (IndexError, ValueError):  # an index or offset out of range
        raise mapped.error("is damaged: a table refers outside its bounds") from None
    return Tables(built_frames, names, strings, root, root_id, frames, allowed, metadata)


def _check_ranges(
    mapped: MappedScene,
    frames: np.ndarray[Any, Any],
    geometry: np.ndarray[Any, Any],
    meshes: np.ndarray[Any, Any],
    type_count: int,
    string_count: int,
    allowed: np.ndarray[Any, Any],
) -> None:
    """The ranges and codes the reader slices, branches or indexes on without Python
    checking them: out-of-range indices raise and are reported as damage."""
    bad = False
    if len(frames):
        ends = frames["geometry_first"].astype(np.int64) + frames["geometry_count"]
        strings = np.concatenate((frames["name"], frames["parent"], frames["variable"]))
        bad = int(ends.max()) > len(geometry) or int(strings.max()) >= string_count
        bad = bad or int(frames["kind"].max()) >= len(_JOINT_KINDS)
    if len(geometry):
        type_ends = geometry["types_first"].astype(np.int64) + geometry["types_count"]
        kinds = geometry["shape"]
        mesh = geometry["mesh"]
        bad = bad or int(type_ends.max()) > type_count or int(mesh.min()) < -1
        bad = bad or int(mesh.max()) >= len(meshes) or int(kinds.max()) > ShapeKind.MESH
        bad = bad or bool(np.any((mesh < 0) & (kinds >= ShapeKind.MESH)))
    if len(allowed):
        bad = bad or int(allowed.max()) >= string_count
    if bad:
        raise mapped.error("is damaged: a table refers outside its bounds")


def _meshes(mapped: MappedScene, table: np.ndarray[Any, Any], strings: list[str]) -> list[Mesh]:
    result: list[Mesh] = []
    data_by_offset: dict[int, MeshData] = {}
    size = len(mapped.map)
    scales = zip(*table["scale"].T.tolist(), strict=True)
    columns = zip(
        table["uri"].tolist(),
        table["path"].tolist(),
        table["sha256"].tolist(),
        table["has_data"].tolist(),
        scales,
        table["vertex_offset"].tolist(),
        table["vertex_count"].tolist(),
        table["triangle_offset"].tolist(),
        table["triangle_count"].tolist(),
        strict=True,
    )
    for uri, path, sha, has_data, scale, v_off, v_n, t_off, t_n in columns:
        data = None
        if has_data:
            data = data_by_offset.get(v_off)
            if data is None:
                if v_off + 12 * v_n > size or t_off + 12 * t_n > size:
                    raise ValueError("a mesh buffer lies outside the file")
                data = _new(MeshData)
                data.__dict__.update(
                    {
                        "vertices": np.frombuffer(mapped.map, _VERTICES, v_n, v_off),
                        "triangles": np.frombuffer(mapped.map, _TRIANGLES, t_n, t_off),
                        "sha256": strings[sha],
                    }
                )
                data_by_offset[v_off] = data
        mesh = _new(Mesh)
        mesh.__dict__.update(
            {"uri": strings[uri], "path": strings[path], "scale": scale, "data": data}
        )
        result.append(mesh)
    return result


def _geometries(
    table: np.ndarray[Any, Any], meshes: list[Mesh], types: list[str]
) -> list[Geometry]:
    columns = zip(
        table["shape"].tolist(),
        table["visual"].tolist(),
        table["collision"].tolist(),
        table["no_shadow"].tolist(),
        table["mesh"].tolist(),
        table["types_first"].tolist(),
        table["types_count"].tolist(),
        table["dims"].tolist(),
        list(table["T"]),
        zip(*table["color"].T.tolist(), strict=True),
        table["alpha"].tolist(),
        zip(*table["specular"].T.tolist(), strict=True),
        strict=True,
    )
    result = []
    for (kind, visual, collision, no_shadow, mesh, t_first, t_n, dims, T, color, alpha,
            specular) in columns:  # fmt: skip
        geometry = _new(Geometry)
        geometry.__dict__.update(
            {
                "shape": meshes[mesh] if mesh >= 0 else _primitive(kind, dims),
                "T_frame_geometry": T,
                "color": color,
                "alpha": alpha,
                "specular": specular,
                "visual": visual == 1,
                "collision": collision == 1,
                "no_shadow": no_shadow == 1,
                "types": frozenset(types[t_first : t_first + t_n]) if t_n else _NO_TYPES,
            }
        )
        result.append(geometry)
    return result


def _frames(
    table: np.ndarray[Any, Any], names: list[str], strings: list[str], geometries: list[Geometry]
) -> tuple[Frame, ...]:
    count = len(names)
    joints: list[Joint | None] = [None] * count
    moving = np.flatnonzero(table["kind"]).tolist()
    if moving:
        rows = table[moving]
        for i, kind, axis, variable, multiplier, offset, has_limits, limits in zip(
            moving,
            rows["kind"].tolist(),
            zip(*rows["axis"].T.tolist(), strict=True),
            rows["variable"].tolist(),
            rows["multiplier"].tolist(),
            rows["offset"].tolist(),
            rows["has_limits"].tolist(),
            rows["limits"].tolist(),
            strict=True,
        ):
            bounds = None
            if has_limits:
                lower, upper, velocity, effort = limits
                bounds = _new(Limits)
                bounds.__dict__.update(
                    {
                        "lower": lower,
                        "upper": upper,
                        "velocity": None if math.isnan(velocity) else velocity,
                        "effort": None if math.isnan(effort) else effort,
                    }
                )
            joint = joints[i] = _new(Joint)
            joint.__dict__.update(
                {
                    "kind": _JOINT_KINDS[kind],
                    "axis": axis,
                    "variable": strings[variable],
                    "multiplier": multiplier,
                    "offset": offset,
                    "limits": bounds,
                }
            )
    inertials: list[Inertial | None] = [None] * count
    with_mass = np.flatnonzero(table["has_inertial"]).tolist()
    if with_mass:
        rows = table[with_mass]
        for i, mass, T, inertia in zip(
            with_mass,
            rows["mass"].tolist(),
            list(table["T_inertial"][with_mass]),
            zip(*rows["inertia"].T.tolist(), strict=True),
            strict=True,
        ):
            inertial = inertials[i] = _new(Inertial)
            inertial.__dict__.update({"mass": mass, "T_frame_inertial": T, "inertia": inertia})
    result = []
    for name, parent, T, joint, first, n, inertial in zip(
        names,
        [strings[i] for i in table["parent"].tolist()],
        list(table["T"]),
        joints,
        table["geometry_first"].tolist(),
        table["geometry_count"].tolist(),
        inertials,
        strict=True,
    ):
        frame = _new(Frame)
        frame.__dict__.update(
            {
                "name": name,
                "parent": parent,
                "T_parent_frame": T,
                "joint": joint,
                "geometry": tuple(geometries[first : first + n]) if n else (),
                "inertial": inertial,
                "origin": None,
            }
        )
        result.append(frame)
    return tuple(result)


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
