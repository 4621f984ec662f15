"""Load triangle meshes (Collada .dae, STL, OBJ, PLY, ... through trimesh).

A mesh becomes :class:`~tmkit.scene.geometry.MeshData`: float32 vertices (m, in the
file's units converted to metres as the file declares) and uint32 triangles, with
duplicate vertices merged and the file's SHA-256 as its cache key. trimesh is
imported on the first load, not when this module is imported.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import numpy.typing as npt

from tmkit.errors import SourceLocation
from tmkit.scene.errors import SceneError
from tmkit.scene.geometry import MeshData

MESH_SUFFIXES = (".dae", ".stl", ".obj", ".ply", ".off", ".glb", ".gltf")


def mesh_data(
    vertices: npt.ArrayLike, triangles: npt.ArrayLike, sha256: str | None = None
) -> MeshData:
    """A :class:`MeshData` of arrays (copied to read-only float32 / uint32)."""
    v = np.ascontiguousarray(vertices, dtype=np.float32).reshape(-1, 3)
    t = np.ascontiguousarray(triangles, dtype=np.uint32).reshape(-1, 3)
    if t.size and int(t.max()) >= len(v):
        raise SceneError(
            f"mesh triangle index {int(t.max())} is out of range ({len(v)} vertices)",
            expected="triangle indices below the vertex count",
        )
    if sha256 is None:
        digest = hashlib.sha256(v.tobytes())
        digest.update(t.tobytes())
        sha256 = digest.hexdigest()
    v.flags.writeable = False
    t.flags.writeable = False
    return MeshData(v, t, sha256)


def load_mesh(path: Path, location: SourceLocation | None = None) -> MeshData:
    """The triangles of the mesh file ``path``; :class:`SceneError` at ``location``
    when it is missing, of an unknown kind, unreadable, or has no triangles."""
    if not path.is_file():
        raise SceneError(
            f"mesh file not found: {path}", location=location, expected="an existing mesh file"
        )
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise SceneError(
            f"unknown mesh file type '{path.suffix}' ({path.name})",
            location=location,
            expected="one of: " + ", ".join(MESH_SUFFIXES),
        )
    content = path.read_bytes()
    digest = hashlib.sha256(content).hexdigest()
    import trimesh

    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as error:  # trimesh raises many kinds for bad files
        raise SceneError(
            f"cannot read mesh {path.name}: {error}",
            location=location,
            expected="a valid mesh file",
        ) from None
    vertices = np.asarray(getattr(loaded, "vertices", ()), dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", ()), dtype=np.int64)
    if vertices.size == 0 or faces.size == 0:
        raise SceneError(
            f"mesh {path.name} has no triangles",
            location=location,
            expected="a mesh with at least one triangle",
        )
    vertices, faces = _merge_duplicates(vertices.reshape(-1, 3), faces.reshape(-1, 3))
    return mesh_data(vertices, faces, digest)


def _merge_duplicates(
    vertices: npt.NDArray[np.float64], faces: npt.NDArray[np.int64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Vertices with equal coordinates (to float32 precision) merged into one."""
    rounded = vertices.astype(np.float32)
    unique, inverse = np.unique(rounded, axis=0, return_inverse=True)
    return unique.astype(np.float64), inverse.reshape(-1)[faces]


class MeshCache:
    """Meshes loaded during one scene load, by resolved path: a mesh used by several
    geometries (or several files) is read once and its data shared."""

    def __init__(self) -> None:
        self._loaded: dict[Path, MeshData] = {}

    def load(self, path: Path, location: SourceLocation | None = None) -> MeshData:
        key = path.resolve()
        data = self._loaded.get(key)
        if data is None:
            data = load_mesh(path, location)
            self._loaded[key] = data
        return data
