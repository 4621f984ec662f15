"""Converted meshes: the STL holds exactly the scene layer's triangles, a second cache
converts nothing, changed content converts anew, files appear whole, and a missing or
unwritable place gives a clear error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from tmkit.scene.geometry import Mesh
from tmkit.scene.meshes import load_mesh
from tmkit.scene.packages import default_search_path
from tmkit.sim import SimError
from tmkit.sim.mesh_cache import FORMAT_VERSION, MeshCache, stl_bytes

BAXTER_MESHES = "package://example-robot-data/robots/baxter_description/meshes"


def cube(path: Path, size: float = 1.0) -> Path:
    trimesh.creation.box(extents=(size, size, size)).export(path)
    return path


def test_converted_file_holds_the_scene_triangles(tmp_path: Path) -> None:
    cache = MeshCache(tmp_path / "cache", default_search_path())
    uri = f"{BAXTER_MESHES}/upper_shoulder/S0.DAE"
    entry = cache.get(Mesh(uri, uri), "S0")
    assert entry.converted and entry.file.suffix == ".stl"
    assert entry.file.parent == tmp_path / "cache" / "mujoco" / FORMAT_VERSION
    scene = load_mesh(entry.source)
    assert entry.sha256 == scene.sha256
    read = trimesh.load(entry.file, force="mesh", process=False)
    expected = scene.vertices[scene.triangles.astype(int)].reshape(-1, 3)
    np.testing.assert_allclose(np.asarray(read.vertices), expected, atol=1e-7)
    assert len(read.faces) == len(scene.triangles)


def test_a_second_cache_converts_nothing(tmp_path: Path) -> None:
    source = cube(tmp_path / "cube.obj")
    first = MeshCache(tmp_path / "cache", default_search_path())
    a = first.get(Mesh(str(source), str(source)), "cube")
    b = first.get(Mesh(str(source), str(source), (2.0, 2.0, 2.0)), "cube scaled")
    assert a.converted and b is a and first.converted == 1 and first.reused == 0
    stamp = a.file.stat().st_mtime_ns
    second = MeshCache(tmp_path / "cache", default_search_path())
    c = second.get(Mesh(str(source), str(source)), "cube")
    assert not c.converted and c.file == a.file and second.reused == 1
    assert c.file.stat().st_mtime_ns == stamp
    cube(source, 2.0)  # new content: a new digest and a new file
    d = MeshCache(tmp_path / "cache", default_search_path()).get(
        Mesh(str(source), str(source)), "cube"
    )
    assert d.converted and d.file != a.file and a.file.exists()
    assert not list((tmp_path / "cache").rglob("*.tmp"))


def test_mesh_data_already_loaded_is_written_without_reading_again(tmp_path: Path) -> None:
    source = cube(tmp_path / "cube.stl")
    data = load_mesh(source)
    source.unlink()  # only the loaded data is left: the cache still writes it
    mesh = Mesh(str(source), str(source), data=data)
    entry = MeshCache(tmp_path / "cache", default_search_path()).get(mesh, "cube")
    assert entry.converted and entry.file.read_bytes() == stl_bytes(data)


def test_missing_mesh_and_unwritable_cache(tmp_path: Path) -> None:
    cache = MeshCache(tmp_path / "cache", default_search_path())
    with pytest.raises(SimError, match="frame 'x': mesh file not found"):
        cache.get(Mesh("package://nowhere/a.stl", "package://nowhere/a.stl"), "frame 'x'")
    source = cube(tmp_path / "cube.obj")
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the cache directory should be")
    with pytest.raises(SimError, match="cannot write to the mesh cache") as error:
        MeshCache(blocked, default_search_path()).get(Mesh(str(source), str(source)), "c")
    assert "cache_dir" in str(error.value)


def test_stl_layout() -> None:
    from tmkit.scene.meshes import mesh_data

    data = mesh_data([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    raw = stl_bytes(data)
    assert len(raw) == 80 + 4 + 50
    assert int.from_bytes(raw[80:84], "little") == 1
    normal = np.frombuffer(raw[84:96], dtype="<f4")
    np.testing.assert_allclose(normal, (0, 0, 1))
