"""Meshes in a form MuJoCo reads, converted once and kept in a cache keyed by content.

MuJoCo reads STL, OBJ and its own formats, not Collada (.dae). Every mesh of a scene is
read the way the scene layer reads it (:func:`tmkit.scene.meshes.load_mesh`: trimesh,
the file's units, duplicate vertices merged), so the simulation collides and draws
exactly the triangles the planner checks, and written as a binary STL named by the
SHA-256 of the source file. A second start finds the file and converts nothing; a
changed source file has another digest and is converted anew. Files are written
atomically (a temporary file in the cache directory, then ``os.replace``), so two
processes filling the cache at once never see half a file.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tmkit.errors import TmkitError
from tmkit.scene.geometry import Mesh, MeshData
from tmkit.scene.meshes import load_mesh
from tmkit.scene.packages import SearchPath, resolve
from tmkit.sim.errors import SimError

#: Bump when the converted format changes, so old caches are not reused.
FORMAT_VERSION = "stl-v1"

_STL_TRIANGLE = np.dtype(
    [("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")]
)


@dataclass(frozen=True)
class CachedMesh:
    """``file``: the converted mesh for ``source`` (its content digest ``sha256``);
    ``converted``: whether this call wrote it (``False``: found in the cache)."""

    source: Path
    file: Path
    sha256: str
    converted: bool


class MeshCache:
    """The converted meshes under ``directory`` (created when first needed).

    One instance serves one model build: a source used by several geometries is
    resolved, hashed and looked up once.
    """

    def __init__(self, directory: Path, search_path: SearchPath) -> None:
        self.directory = directory / "mujoco" / FORMAT_VERSION
        self.search_path = search_path
        self._seen: dict[str, CachedMesh] = {}

    @property
    def converted(self) -> int:
        """How many meshes this instance converted (the rest came from the cache)."""
        return sum(1 for m in self._seen.values() if m.converted)

    @property
    def reused(self) -> int:
        return sum(1 for m in self._seen.values() if not m.converted)

    def get(self, mesh: Mesh, what: str) -> CachedMesh:
        """The converted file of ``mesh`` (``what`` names its geometry in errors)."""
        data = mesh.data
        if data is not None:  # loaded already (the source file need not exist here)
            source, key = Path(mesh.path), f"data:{data.sha256}"
        else:
            source = self._source(mesh, what)
            key = str(source)
        found = self._seen.get(key)
        if found is not None:
            return found
        sha256 = data.sha256 if data is not None else _file_digest(source, what)
        target = self.directory / f"{sha256}.stl"
        converted = False
        if not target.is_file():
            if data is None:
                try:
                    data = load_mesh(source)
                except TmkitError as error:
                    raise SimError(f"{what}: {error.message}", expected=error.expected) from None
            self._write(target, data)
            converted = True
        result = CachedMesh(source, target, sha256, converted)
        self._seen[key] = result
        return result

    def _source(self, mesh: Mesh, what: str) -> Path:
        """The mesh file on this machine: its resolved path if it exists, else its URI
        resolved through the search path (meshes of a scene received as a message)."""
        path = Path(mesh.path)
        if "://" not in mesh.path and path.is_file():
            return path
        try:
            return resolve(mesh.uri, Path.cwd(), self.search_path, None, "mesh file")
        except TmkitError as error:
            raise SimError(f"{what}: {error.message}", expected=error.expected) from None

    def _write(self, target: Path, data: MeshData) -> None:
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            handle, temporary = tempfile.mkstemp(dir=self.directory, suffix=".tmp")
        except OSError as error:
            raise SimError(
                f"cannot write to the mesh cache {self.directory}: {error.strerror}",
                expected="a writable cache directory (parameter cache_dir)",
            ) from None
        try:
            with os.fdopen(handle, "wb") as out:
                out.write(stl_bytes(data))
            os.replace(temporary, target)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise


def stl_bytes(data: MeshData) -> bytes:
    """``data`` as a binary STL (80-byte header, triangle count, triangles)."""
    corners = data.vertices[data.triangles.astype(np.intp)]  # (m, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    triangles = np.zeros(len(corners), dtype=_STL_TRIANGLE)
    triangles["normal"] = normals
    triangles["vertices"] = corners
    header = f"tmkit {FORMAT_VERSION} {data.sha256}".encode()[:80].ljust(80, b" ")
    return header + np.uint32(len(corners)).tobytes() + triangles.tobytes()


def _file_digest(path: Path, what: str) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as error:
        raise SimError(
            f"{what}: cannot read mesh file {path}: {error.strerror}",
            expected="a readable mesh file",
        ) from None
