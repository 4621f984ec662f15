"""Read the tables of a memory-mapped compiled scene (checked, never trusted blindly).

The tables are read with a handful of numpy calls; every index and range a frame's
builder (:mod:`tmkit.scene.compiled_frames`) will follow is range-checked here,
vectorized, so a damaged (or hostile, re-checksummed) file is a :class:`SceneError` at
load, never a crash later. The frames themselves are built on first use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from tmkit.scene import compiled_format as fmt
from tmkit.scene.compiled_frames import JOINT_KINDS, FrameTable
from tmkit.scene.errors import SceneError
from tmkit.scene.fragment import SceneFragment
from tmkit.scene.geometry import ShapeKind
from tmkit.scene.graph import SceneMetadata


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

    frames: FrameTable
    names: list[str]
    parents: list[str]
    strings: list[str]
    root: str
    root_id: int
    frame_ints: np.ndarray[Any, Any]  # the int columns of the frame table
    allowed_ids: np.ndarray[Any, Any]  # string ids, two per pair
    metadata: SceneMetadata

    def fragment(self, source: str) -> SceneFragment:
        """The frames and allowed pairs as a fragment (for composition)."""
        strings = self.strings
        names = [strings[i] for i in self.allowed_ids.tolist()]
        pairs = tuple(zip(names[0::2], names[1::2], strict=True))
        return SceneFragment(self.frames.frames(), pairs, self.metadata, self.root, source)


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
    frame_ints = frames["ints"]
    _check_ranges(mapped, frame_ints, geometry, len(meshes), len(type_ids), len(strings), allowed)
    _check_meshes(mapped, meshes, len(strings))
    try:
        types = [strings[i] for i in type_ids]
        rows = frame_ints.tolist()
        name_of = strings.__getitem__
        names = list(map(name_of, frame_ints[:, fmt.F_NAME].tolist()))
        parents = list(map(name_of, frame_ints[:, fmt.F_PARENT].tolist()))
        metadata = SceneMetadata(
            sources=tuple(strings[i] for i in lists[sources_first : sources_first + sources_n]),
            robot_description=description,
            urdf_paths=tuple(strings[i] for i in lists[urdfs_first : urdfs_first + urdfs_n]),
        )
        root = strings[root_id]
    except IndexError:  # an index out of range
        raise mapped.error("is damaged: a table refers outside its bounds") from None
    table = FrameTable(mapped.map, frames, rows, names, parents, strings, geometry, meshes, types)
    return Tables(table, names, parents, strings, root, root_id, frame_ints, allowed, metadata)


def _check_ranges(
    mapped: MappedScene,
    frame_ints: np.ndarray[Any, Any],
    geometry: np.ndarray[Any, Any],
    mesh_count: int,
    type_count: int,
    string_count: int,
    allowed: np.ndarray[Any, Any],
) -> None:
    """The ranges and codes the reader slices, branches or indexes on without Python
    checking them: out-of-range indices raise and are reported as damage."""
    bad = False
    if len(frame_ints):
        low = frame_ints.min(axis=0).tolist()
        high = frame_ints.max(axis=0).tolist()
        ends = frame_ints[:, fmt.F_GEOMETRY_FIRST].astype(np.int64)
        ends += frame_ints[:, fmt.F_GEOMETRY_COUNT]
        bad = min(low[: fmt.F_GEOMETRY_COUNT + 1]) < -1 or int(ends.max()) > len(geometry)
        bad = bad or min(low[fmt.F_NAME], low[fmt.F_PARENT], low[fmt.F_VARIABLE]) < 0
        bad = bad or max(high[fmt.F_NAME], high[fmt.F_PARENT], high[fmt.F_VARIABLE]) >= string_count
        bad = bad or low[fmt.F_KIND] < 0 or high[fmt.F_KIND] >= len(JOINT_KINDS)
    if len(geometry):
        ints = geometry["ints"]
        low = ints.min(axis=0).tolist()
        high = ints.max(axis=0).tolist()
        type_ends = ints[:, fmt.G_TYPES_FIRST].astype(np.int64) + ints[:, fmt.G_TYPES_COUNT]
        bad = bad or min(low) < -1 or low[fmt.G_TYPES_FIRST] < 0 or low[fmt.G_TYPES_COUNT] < 0
        bad = bad or int(type_ends.max()) > type_count or high[fmt.G_MESH] >= mesh_count
        bad = bad or low[fmt.G_SHAPE] < 0 or high[fmt.G_SHAPE] > ShapeKind.MESH
        kinds, mesh = ints[:, fmt.G_SHAPE], ints[:, fmt.G_MESH]
        bad = bad or bool(np.any((mesh < 0) & (kinds >= ShapeKind.MESH)))
    if len(allowed):
        bad = bad or int(allowed.max()) >= string_count
    if bad:
        raise mapped.error("is damaged: a table refers outside its bounds")


def _check_meshes(mapped: MappedScene, meshes: np.ndarray[Any, Any], string_count: int) -> None:
    """Mesh string ids in range, and each mesh's buffers inside the file."""
    size = len(mapped.map)
    for uri, path, sha, has_data, v_off, v_n, t_off, t_n in meshes["ints"].tolist():
        if max(uri, path, sha) >= string_count or (
            has_data and (v_off + 12 * v_n > size or t_off + 12 * t_n > size)
        ):
            raise mapped.error("is damaged: a mesh refers outside the file or its strings")
