"""Mesh loading: triangles in metres as the mesh file says, merged vertices, cache,
and clear errors for missing, unknown or empty files."""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pytest

from tmkit.scene import SceneError
from tmkit.scene.meshes import MeshCache, load_mesh, mesh_data
from tmkit.scene.packages import default_search_path, resolve

GRIPPER = (
    "package://example-robot-data/robots/baxter_description/meshes/electric_gripper/"
    "electric_gripper_base.DAE"
)
TRIANGLE = (
    "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
    "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\n"
    "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n"
)


def test_a_collada_mesh_matches_assimp_through_coal() -> None:
    path = resolve(GRIPPER, Path.cwd(), default_search_path())
    data = load_mesh(path)
    assert data.vertices.dtype == np.float32 and data.triangles.dtype == np.uint32
    assert not data.vertices.flags.writeable and int(data.triangles.max()) < len(data.vertices)
    bvh = coal.MeshLoader().load(str(path), np.ones(3))
    reference = np.array(bvh.vertices())
    assert np.allclose(data.vertices.min(axis=0), reference.min(axis=0), atol=1e-6)
    assert np.allclose(data.vertices.max(axis=0), reference.max(axis=0), atol=1e-6)
    assert len(data.sha256) == 64


def test_duplicate_vertices_are_merged(tmp_path: Path) -> None:
    path = tmp_path / "square.stl"
    path.write_text(TRIANGLE)
    data = load_mesh(path)
    assert len(data.vertices) == 4 and len(data.triangles) == 2  # 6 corners, 4 distinct
    corners = {tuple(v) for v in data.vertices[data.triangles].reshape(-1, 3).tolist()}
    assert corners == {(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)}


def test_the_cache_reads_a_file_once(tmp_path: Path) -> None:
    path = tmp_path / "square.stl"
    path.write_text(TRIANGLE)
    cache = MeshCache()
    assert cache.load(path) is cache.load(tmp_path / "." / "square.stl")


def test_bad_mesh_files(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="mesh file not found"):
        load_mesh(tmp_path / "none.stl")
    (tmp_path / "mesh.xyz").write_text("1 2 3")
    with pytest.raises(SceneError, match=r"unknown mesh file type '\.xyz'"):
        load_mesh(tmp_path / "mesh.xyz")
    (tmp_path / "empty.stl").write_text("solid e\nendsolid e\n")
    with pytest.raises(SceneError, match=r"has no triangles|cannot read mesh"):
        load_mesh(tmp_path / "empty.stl")
    (tmp_path / "junk.dae").write_text("<not collada")
    with pytest.raises(SceneError, match=r"cannot read mesh junk\.dae"):
        load_mesh(tmp_path / "junk.dae")
    with pytest.raises(SceneError, match="out of range"):
        mesh_data(np.zeros((3, 3)), [[0, 1, 5]])
