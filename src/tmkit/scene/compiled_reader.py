"""Build scene values from the tables of a memory-mapped compiled scene.

The tables are read column by column (one numpy call per column) and the values are
assembled directly: a compiled file holds only values its writer took from a checked
scene graph (and its checksum proved intact), so the checks of the normal
constructors are not repeated. Transforms and mesh buffers are read-only views of the
map, never copies.
"""

from __future__ import annotations

import math
from typing import Any, Protocol, TypeVar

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

T = TypeVar("T")
_JOINT_KINDS = tuple(JointKind)  # index = stored value
_NO_TYPES: frozenset[str] = frozenset()


class MappedScene(Protocol):
    """What the reader needs of a checked memory map."""

    map: Any
    name: str
    tables_offset: int

    def array(self, dtype: np.dtype[Any], offset: int, count: int) -> np.ndarray[Any, Any]: ...

    def error(self, what: str) -> SceneError: ...


def _assemble(cls: type[T], fields: dict[str, Any]) -> T:
    """An instance of the (frozen) dataclass ``cls`` with exactly ``fields``, without
    running its constructor's checks (see the module docstring)."""
    instance = object.__new__(cls)
    instance.__dict__.update(fields)
    return instance


def read_tables(mapped: MappedScene) -> SceneFragment:
    """The fragment stored in ``mapped``."""
    directory = fmt.DIRECTORY.unpack_from(mapped.map, mapped.tables_offset)
    s_off, s_len, f_off, f_n, g_off, g_n, m_off, m_n, t_off, t_n, a_off, a_n, l_off, l_n = (
        directory[:14]
    )
    root_id, description_id, sources_first, sources_n, urdfs_first, urdfs_n = directory[14:]
    strings = bytes(mapped.map[s_off : s_off + s_len]).decode("utf-8").split("\0")
    frames = mapped.array(fmt.FRAME, f_off, f_n)
    geometry = mapped.array(fmt.GEOMETRY, g_off, g_n)
    meshes = mapped.array(fmt.MESH, m_off, m_n)
    type_ids = mapped.array(fmt.U32, t_off, t_n).tolist()
    allowed = mapped.array(fmt.U32, a_off, 2 * a_n).tolist()
    lists = mapped.array(fmt.U32, l_off, l_n).tolist()
    _check_ranges(mapped, frames, geometry, len(type_ids))
    try:
        types = [strings[i] for i in type_ids]
        built_geometry = _geometries(geometry, _meshes(mapped, meshes, strings), types)
        built_frames = _frames(frames, strings, built_geometry)
        metadata = SceneMetadata(
            sources=tuple(strings[i] for i in lists[sources_first : sources_first + sources_n]),
            robot_description=strings[description_id],
            urdf_paths=tuple(strings[i] for i in lists[urdfs_first : urdfs_first + urdfs_n]),
        )
        names = [strings[i] for i in allowed]
        root = strings[root_id]
    except (IndexError, ValueError):  # an index or offset out of range
        raise mapped.error("is damaged: a table refers outside its bounds") from None
    pairs = tuple(zip(names[0::2], names[1::2], strict=True))
    return SceneFragment(built_frames, pairs, metadata, root, mapped.name)


def _check_ranges(
    mapped: MappedScene,
    frames: np.ndarray[Any, Any],
    geometry: np.ndarray[Any, Any],
    type_count: int,
) -> None:
    """The ranges and codes the reader slices or branches on without Python checking
    them: out-of-range list indices and buffer offsets raise and are reported as damage
    by the caller."""
    bad = False
    if len(frames):
        ends = frames["geometry_first"].astype(np.int64) + frames["geometry_count"]
        bad = int(ends.max()) > len(geometry)
    if len(geometry):
        type_ends = geometry["types_first"].astype(np.int64) + geometry["types_count"]
        kinds = geometry["shape"]
        mesh = geometry["mesh"]
        bad = bad or int(type_ends.max()) > type_count or int(mesh.min()) < -1
        bad = bad or bool(np.any((mesh < 0) & (kinds >= ShapeKind.MESH)))
    if bad:
        raise mapped.error("is damaged: a table refers outside its bounds")


def _meshes(mapped: MappedScene, table: np.ndarray[Any, Any], strings: list[str]) -> list[Mesh]:
    result: list[Mesh] = []
    data_by_offset: dict[int, MeshData] = {}
    for uri, path, sha, has_data, scale, v_off, v_n, t_off, t_n in table.tolist():
        data = None
        if has_data:
            data = data_by_offset.get(v_off)
            if data is None:
                if v_off + 12 * v_n > len(mapped.map) or t_off + 12 * t_n > len(mapped.map):
                    raise ValueError("a mesh buffer lies outside the file")
                vertices = np.frombuffer(mapped.map, fmt.VERTEX, 3 * v_n, v_off).reshape(v_n, 3)
                triangles = np.frombuffer(mapped.map, fmt.INDEX, 3 * t_n, t_off).reshape(t_n, 3)
                data = _assemble(
                    MeshData, {"vertices": vertices, "triangles": triangles, "sha256": strings[sha]}
                )
                data_by_offset[v_off] = data
        result.append(
            _assemble(
                Mesh,
                {"uri": strings[uri], "path": strings[path], "scale": tuple(scale), "data": data},
            )
        )
    return result


def _geometries(
    table: np.ndarray[Any, Any], meshes: list[Mesh], types: list[str]
) -> list[Geometry]:
    Ts = table["T"]
    columns = zip(
        table["shape"].tolist(),
        table["visual"].tolist(),
        table["collision"].tolist(),
        table["no_shadow"].tolist(),
        table["mesh"].tolist(),
        table["types_first"].tolist(),
        table["types_count"].tolist(),
        table["dims"].tolist(),
        table["color"].tolist(),
        table["alpha"].tolist(),
        table["specular"].tolist(),
        strict=True,
    )
    result = []
    for i, (kind, visual, collision, no_shadow, mesh, t_first, t_n, dims, color, alpha,
            specular) in enumerate(columns):  # fmt: skip
        result.append(
            _assemble(
                Geometry,
                {
                    "shape": meshes[mesh] if mesh >= 0 else _primitive(kind, dims),
                    "T_frame_geometry": Ts[i],
                    "color": tuple(color),
                    "alpha": alpha,
                    "specular": tuple(specular),
                    "visual": visual == 1,
                    "collision": collision == 1,
                    "no_shadow": no_shadow == 1,
                    "types": frozenset(types[t_first : t_first + t_n]) if t_n else _NO_TYPES,
                },
            )
        )
    return result


def _frames(
    table: np.ndarray[Any, Any], strings: list[str], geometries: list[Geometry]
) -> tuple[Frame, ...]:
    Ts = table["T"]
    T_inertials = table["T_inertial"]
    kinds = table["kind"].tolist()
    joints: dict[int, Joint] = {}
    moving = [i for i, kind in enumerate(kinds) if kind != JointKind.FIXED]
    if moving:
        rows = table[moving]
        for i, axis, variable, multiplier, offset, has_limits, limits in zip(
            moving,
            rows["axis"].tolist(),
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
                bounds = _assemble(
                    Limits,
                    {
                        "lower": lower,
                        "upper": upper,
                        "velocity": None if math.isnan(velocity) else velocity,
                        "effort": None if math.isnan(effort) else effort,
                    },
                )
            joints[i] = _assemble(
                Joint,
                {
                    "kind": _JOINT_KINDS[kinds[i]],
                    "axis": tuple(axis),
                    "variable": strings[variable],
                    "multiplier": multiplier,
                    "offset": offset,
                    "limits": bounds,
                },
            )
    inertials: dict[int, Inertial] = {}
    with_mass = np.flatnonzero(table["has_inertial"]).tolist()
    if with_mass:
        rows = table[with_mass]
        for i, mass, inertia in zip(
            with_mass, rows["mass"].tolist(), rows["inertia"].tolist(), strict=True
        ):
            inertials[i] = _assemble(
                Inertial,
                {"mass": mass, "T_frame_inertial": T_inertials[i], "inertia": tuple(inertia)},
            )
    names = [strings[i] for i in table["name"].tolist()]
    parents = [strings[i] for i in table["parent"].tolist()]
    firsts = table["geometry_first"].tolist()
    counts = table["geometry_count"].tolist()
    joint_of = joints.get
    inertial_of = inertials.get
    return tuple(
        _assemble(
            Frame,
            {
                "name": names[i],
                "parent": parents[i],
                "T_parent_frame": Ts[i],
                "joint": joint_of(i),
                "geometry": tuple(geometries[firsts[i] : firsts[i] + counts[i]]),
                "inertial": inertial_of(i),
                "origin": None,
            },
        )
        for i in range(len(names))
    )


def _primitive(kind: int, dims: list[float]) -> Shape:
    if kind == ShapeKind.BOX:
        return _assemble(Box, {"dimension": (dims[0], dims[1], dims[2])})
    if kind == ShapeKind.SPHERE:
        return _assemble(Sphere, {"radius": dims[0]})
    if kind == ShapeKind.CYLINDER:
        return _assemble(Cylinder, {"height": dims[0], "radius": dims[1]})
    if kind == ShapeKind.CONE:
        return Cone(dims[0], dims[1], dims[2])
    return Grid((dims[0], dims[1]), (dims[2], dims[3]), dims[4])
