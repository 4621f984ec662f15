"""Compiled scenes: load equals parse, memory-mapped buffers, composition, bad files."""

from __future__ import annotations

import dataclasses
import threading
from pathlib import Path

import numpy as np
import pytest
import xxhash

from tmkit.scene import Frame, Geometry, Mesh, SceneError, SceneGraph
from tmkit.scene import compiled_format as fmt
from tmkit.scene.compiled import load_compiled, read_info, write_compiled
from tmkit.scene.compose import load_scene

SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter"


@pytest.fixture(scope="module")
def baxter_blocks() -> SceneGraph:
    return load_scene([SCENES / "baxter-blocks.robray"])


@pytest.fixture(scope="module")
def compiled(baxter_blocks: SceneGraph, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("compiled") / "scene.tmks"
    write_compiled(baxter_blocks, path)
    return path


def assert_same_scene(a: SceneGraph, b: SceneGraph) -> None:
    assert a.names() == b.names()
    for frame in a.frames():
        assert b[frame.name] == frame, frame.name
    assert a.allowed_collisions == b.allowed_collisions
    assert a.variables == b.variables
    assert a.root == b.root


def test_compiled_load_equals_the_parsed_scene(baxter_blocks: SceneGraph, compiled: Path) -> None:
    loaded = load_compiled(compiled)
    assert_same_scene(baxter_blocks, loaded)
    assert loaded.metadata == baxter_blocks.metadata
    # every field of every value is set (the reader assembles values directly)
    for frame in loaded.frames():
        assert set(vars(frame)) == {f.name for f in dataclasses.fields(Frame)}
        for geometry in frame.geometry:
            assert set(vars(geometry)) == {f.name for f in dataclasses.fields(Geometry)}


def test_mesh_buffers_are_views_of_the_map_and_shared(compiled: Path) -> None:
    loaded = load_compiled(compiled)
    meshes = [g.shape for f in loaded.frames() for g in f.geometry if isinstance(g.shape, Mesh)]
    assert meshes
    for mesh in meshes:
        assert mesh.data is not None
        vertices = mesh.data.vertices
        assert not vertices.flags.writeable and not vertices.flags.owndata
        assert vertices.ctypes.data % fmt.ALIGNMENT == 0  # aligned buffers
        assert vertices.dtype == np.float32 and mesh.data.triangles.dtype == np.uint32
    by_path: dict[str, object] = {}
    for mesh in meshes:  # one file's data is one object, however many geometries use it
        assert by_path.setdefault(mesh.path, mesh.data) is mesh.data


def test_writing_is_deterministic_and_atomic(baxter_blocks: SceneGraph, tmp_path: Path) -> None:
    a, b = tmp_path / "a.tmks", tmp_path / "b.tmks"
    write_compiled(baxter_blocks, a)
    write_compiled(load_compiled(a), b)
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.tmks", "b.tmks"]  # no temp left


def test_robot_and_environment_compiled_apart_compose(tmp_path: Path) -> None:
    robot_sources = [SCENES / "baxter.robray"]
    robot = load_scene(robot_sources)
    cup = tmp_path / "cup.robray"  # an environment frame hanging under a robot frame
    cup.write_text("frame cup { parent right_gripper; geometry { shape sphere; radius .02; } }")
    full = load_scene([*robot_sources, SCENES / "table.robray", SCENES / "blocks.robray", cup])
    write_compiled(robot, tmp_path / "robot.tmks")
    write_compiled(full, tmp_path / "env.tmks", base=robot)
    robot_only = load_compiled(tmp_path / "robot.tmks")
    assert "block_a" not in robot_only and "right_gripper" in robot_only
    composed = load_compiled([tmp_path / "robot.tmks", tmp_path / "env.tmks"])
    assert set(composed.names()) == set(full.names())
    for frame in full.frames():
        assert composed[frame.name] == frame
    assert composed.allowed_collisions == full.allowed_collisions
    assert composed.metadata.robot_description == full.metadata.robot_description
    with pytest.raises(SceneError, match=r"frame '\w+' of .* is also in"):
        load_compiled([tmp_path / "env.tmks", tmp_path / "robot.tmks", tmp_path / "env.tmks"])
    # a compiled robot extended by a parsed scene file
    mixed = load_scene([tmp_path / "robot.tmks", SCENES / "table.robray"])
    assert mixed.parent("front_table") == "table_base"
    with pytest.raises(SceneError, match=r"'cup' of .*env.tmks hangs under 'right_gripper'"):
        load_compiled([tmp_path / "env.tmks"])  # the environment alone lacks its parents


def test_a_damaged_file_is_reported(compiled: Path, tmp_path: Path) -> None:
    content = compiled.read_bytes()
    info = read_info(compiled)
    bad = tmp_path / "bad.tmks"

    def expect(data: bytes, message: str, verify: bool = True) -> None:
        bad.write_bytes(data)
        with pytest.raises(SceneError, match=message) as error:
            load_compiled(bad, verify=verify)
        assert "expected" in str(error.value)

    expect(content[:100], "truncated: 100 bytes")
    expect(content[: len(content) // 2], "truncated or damaged")
    expect(b"NOTSCENE" + content[8:], "is not a compiled TMKit scene")
    version = bytearray(content)
    version[8:12] = (99).to_bytes(4, "little")
    expect(bytes(version), "format version 99")
    tables = bytearray(content)
    tables[fmt.HEADER_SIZE + 300] ^= 0xFF
    expect(bytes(tables), "checksum mismatch in its tables")
    data = bytearray(content)
    data[info.file_size - 1000] ^= 0xFF
    expect(bytes(data), "checksum mismatch in its mesh data")
    bad.write_bytes(bytes(data))
    load_compiled(bad, verify=False)  # only the tables were checked
    with pytest.raises(SceneError, match="cannot read compiled scene"):
        load_compiled(tmp_path / "missing.tmks")


def test_header_information(compiled: Path) -> None:
    info = read_info(compiled)
    assert info.version == fmt.VERSION and info.file_size == compiled.stat().st_size
    assert info.data_size > 1_000_000  # the Baxter meshes


def test_each_frame_is_built_once_and_shared_by_derived_graphs(compiled: Path) -> None:
    """Frames are built on first use: one object per frame for every caller, every
    thread and every graph derived from the loaded one."""
    loaded = load_compiled(compiled)
    seen: list[Frame] = []
    barrier = threading.Barrier(4)

    def ask() -> None:
        barrier.wait()
        seen.append(loaded["block_a"])

    threads = [threading.Thread(target=ask) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert all(frame is seen[0] for frame in seen)
    moved = loaded.reparent("block_a", "end_effector_grasp")
    assert moved["block_b"] is loaded["block_b"] and moved["right_s0"] is loaded["right_s0"]
    assert (
        moved["block_a"] is not loaded["block_a"]
        and loaded.parent("block_a") != "end_effector_grasp"
    )
    without = moved.remove("block_c")
    assert "block_c" not in without and "block_c" in loaded and len(without) == len(loaded) - 1
    assert without.get("block_c") is None and without["block_b"] is loaded["block_b"]
    meshes = {id(g.shape) for f in loaded.frames() for g in f.geometry if isinstance(g.shape, Mesh)}
    again = {id(g.shape) for f in loaded.frames() for g in f.geometry if isinstance(g.shape, Mesh)}
    assert meshes == again


def reseal(data: bytearray) -> bytes:
    """``data`` with both checksums made to match again (a hostile or buggy writer)."""
    fields = list(fmt.HEADER.unpack_from(data, 0))
    t_off, t_size, d_off, d_size = fields[4:8]
    digest = xxhash.xxh3_64()
    digest.update(bytes(data[: fmt.HASHED_HEADER_BYTES]))
    digest.update(bytes(data[t_off : t_off + t_size]))
    fields[8] = digest.intdigest()
    fields[9] = xxhash.xxh3_64_intdigest(bytes(data[d_off : d_off + d_size]))
    fmt.HEADER.pack_into(data, 0, *fields)
    return bytes(data)


def test_bad_tables_behind_good_checksums_fail_at_load(compiled: Path, tmp_path: Path) -> None:
    """What a frame's builder will follow is checked when the file loads, and a parent
    index that does not prove the tree sends the file through the general checks."""
    content = compiled.read_bytes()
    directory = fmt.DIRECTORY.unpack_from(content, fmt.HEADER_SIZE)
    frames_at, meshes_at = directory[2], directory[6]
    bad = tmp_path / "bad.tmks"

    def damaged(offset: int, value: int, form: str) -> bytes:
        data = bytearray(content)
        data[offset : offset + np.dtype(form).itemsize] = np.array(value, form).tobytes()
        return reseal(data)

    count_column = fmt.MESH.fields["ints"][1] + 8 * fmt.M_VERTEX_COUNT
    bad.write_bytes(damaged(meshes_at + count_column, 2**40, "<u8"))
    with pytest.raises(SceneError, match="a mesh refers outside the file"):
        load_compiled(bad)
    parent_column = fmt.FRAME.fields["ints"][1] + 4 * fmt.F_PARENT_INDEX
    second = frames_at + fmt.FRAME.itemsize  # frame 1 claims to be under frame 5: a cycle
    bad.write_bytes(damaged(second + parent_column, 5, "<i4"))
    assert load_compiled(bad).names() == load_compiled(compiled).names()  # names rule
    pairs_at = directory[10]  # a pair stored (b, a) is still the pair (a, b)
    data = bytearray(content)
    a, b = data[pairs_at : pairs_at + 4], data[pairs_at + 4 : pairs_at + 8]
    data[pairs_at : pairs_at + 8] = b + a
    bad.write_bytes(reseal(data))
    assert load_compiled(bad).allowed_collisions == load_compiled(compiled).allowed_collisions
    data = bytearray(content)
    name_column = fmt.FRAME.fields["ints"][1] + 4 * fmt.F_NAME
    first_name = data[frames_at + name_column : frames_at + name_column + 4]
    data[second + name_column : second + name_column + 4] = first_name  # a duplicate
    bad.write_bytes(reseal(data))
    with pytest.raises(SceneError, match=r"frame .base. of .*bad.tmks is also in"):
        load_compiled(bad)
    # two frames each other's parent (by name): the general checks find the cycle and
    # the error names the file
    data = bytearray(content)
    parent_name = fmt.FRAME.fields["ints"][1] + 4 * fmt.F_PARENT
    names = [data[at + name_column : at + name_column + 4] for at in (frames_at, second)]
    data[frames_at + parent_name : frames_at + parent_name + 4] = names[1]
    data[second + parent_name : second + parent_name + 4] = names[0]
    data[frames_at + parent_column : frames_at + parent_column + 4] = np.array(1, "<i4").tobytes()
    data[second + parent_column : second + parent_column + 4] = np.array(0, "<i4").tobytes()
    bad.write_bytes(reseal(data))
    with pytest.raises(SceneError, match=r"compiled scene .*bad.tmks: .*cycle") as raised:
        load_compiled(bad)
    assert str(bad) in str(raised.value)


def test_a_file_of_the_previous_format_asks_to_be_recompiled(
    compiled: Path, tmp_path: Path
) -> None:
    old = bytearray(compiled.read_bytes())
    old[8:12] = (1).to_bytes(4, "little")
    (tmp_path / "old.tmks").write_bytes(bytes(old))
    with pytest.raises(SceneError, match="format version 1; this tmkit reads version 2") as error:
        load_compiled(tmp_path / "old.tmks")
    assert "recompiled" in str(error.value) and "tmkit scene compile" in str(error.value)
