"""The scene node's persisted state: reparents survive a write and a read back onto a
freshly loaded scene; the file is replaced atomically; bad files are located errors."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_scene_graph import arm_scene

from tmkit.scene import SceneError
from tmkit.scene.state_file import read_state, restore_scene, scene_state, write_state

SOURCES = ("arm.robray",)


@settings(max_examples=50, deadline=None)
@given(st.tuples(st.floats(-2, 2), st.floats(-1, 1), st.floats(0, 0.08)), st.booleans())
def test_a_written_state_restores_the_same_scene(
    tmp_path_factory: pytest.TempPathFactory, q: tuple[float, float, float], release: bool
) -> None:
    loaded = arm_scene()
    config = loaded.variables.configuration(
        dict(zip(("shoulder", "elbow", "slide"), q, strict=True))
    )
    current = loaded.reparent("block", "gripper", config)
    if release:
        current = current.reparent("block", "table", config.with_values({"shoulder": 0.0}))
    path = tmp_path_factory.mktemp("state") / "scene.json"
    write_state(path, scene_state(loaded, current, 5, SOURCES, "s1"))
    state = read_state(path)
    assert state is not None and state.revision == 5 and state.session == "s1"
    assert state.sources == SOURCES and [m.frame for m in state.moved] == ["block"]
    restored = restore_scene(arm_scene(), state)
    for name in current.order:
        assert restored[name].parent == current[name].parent
        np.testing.assert_array_equal(restored[name].T_parent_frame, current[name].T_parent_frame)
    np.testing.assert_allclose(
        restored.T_world("block_top", config), current.T_world("block_top", config), atol=1e-12
    )


def test_nothing_moved_is_an_empty_state_and_frames_swapping_places_restore() -> None:
    loaded = arm_scene(extra_objects=2)
    assert scene_state(loaded, loaded, 1, SOURCES, "").moved == ()
    # object_0 goes under object_1, then object_1 under the block: applied in the
    # current graph's order, no intermediate graph has a cycle
    current = loaded.reparent("object_0", "object_1").reparent("object_1", "block_top")
    state = scene_state(loaded, current, 3, SOURCES, "")
    restored = restore_scene(loaded, state)
    assert restored.ancestors("object_0")[:2] == ("object_1", "block_top")


def test_contacts_allowed_and_ended_since_load_are_kept(tmp_path: Path) -> None:
    loaded = arm_scene().allow_collision("base", "table")
    current = loaded.reparent("block", "gripper").allow_collision("block", "gripper")
    current = current.with_allowed_collisions(current.allowed_collisions - {("base", "table")})
    state = scene_state(loaded, current, 4, SOURCES, "")
    assert state.allowed == (("block", "gripper"),) and state.ended == (("base", "table"),)
    path = tmp_path / "scene.json"
    write_state(path, state)
    again = read_state(path)
    assert again == state
    restored = restore_scene(loaded, again)
    assert restored.allowed_collisions == current.allowed_collisions
    # a state file written before contacts were kept has none
    document = json.loads(path.read_text())
    del document["allowed"], document["ended"]
    path.write_text(json.dumps(document))
    old = read_state(path)
    assert old is not None and old.allowed == () and old.ended == ()
    with pytest.raises(SceneError, match="frame of an allowed contact"):
        restore_scene(loaded, replace(state, allowed=(("block", "ghost"),)))


def test_the_file_is_replaced_whole_and_leaves_no_temporary(tmp_path: Path) -> None:
    loaded = arm_scene()
    path = tmp_path / "scene.json"
    write_state(path, scene_state(loaded, loaded, 1, SOURCES, ""))
    first = path.stat().st_ino
    write_state(path, scene_state(loaded, loaded.reparent("block", "world"), 2, SOURCES, ""))
    assert path.stat().st_ino != first  # a new file renamed over the old one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]
    assert json.loads(path.read_text())["revision"] == 2


def test_an_unwritable_directory_is_a_scene_error(tmp_path: Path) -> None:
    loaded = arm_scene()
    with pytest.raises(SceneError, match="cannot write the scene state"):
        write_state(tmp_path / "missing" / "scene.json", scene_state(loaded, loaded, 1, (), ""))


def test_no_file_is_no_state(tmp_path: Path) -> None:
    assert read_state(tmp_path / "none.json") is None


def good_document() -> dict[str, object]:
    T = np.eye(4).ravel().tolist()
    return {
        "format": "tmkit-scene-state",
        "version": 1,
        "revision": 2,
        "sources": ["a"],
        "session": "",
        "moved": [{"frame": "block", "parent": "gripper", "T_parent_frame": T}],
    }


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"format": "other"}, "not a scene state file"),
        ({"version": 9}, "version 9"),
        ({"revision": 0}, "revision is 0"),
        ({"revision": True}, "revision is True"),
        ({"sources": "a"}, "sources is 'a'"),
        ({"moved": [{"frame": "block", "parent": ""}]}, "parent ''"),
        (
            {"moved": [{"frame": "b", "parent": "g", "T_parent_frame": [float("nan")] * 16}]},
            "16 finite numbers",
        ),
        (
            {"moved": [{"frame": "b", "parent": "g", "T_parent_frame": [2.0] * 16}]},
            "not a rigid transform",
        ),
        ({"allowed": [["a"]]}, "pairs of two different frame names"),
        ({"allowed": [["a", "a"]]}, "pairs of two different frame names"),
        ({"ended": "a b"}, "ended is 'a b'"),
    ],
)
def test_bad_documents_are_errors_naming_the_file(
    tmp_path: Path, change: dict[str, object], words: str
) -> None:
    path = tmp_path / "scene.json"
    path.write_text(json.dumps({**good_document(), **change}))
    with pytest.raises(SceneError, match=words) as caught:
        read_state(path)
    assert str(path) in str(caught.value)


def test_malformed_json_names_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_text('{"format": "tmkit-scene-state",\n "revision": 2,,\n}')
    with pytest.raises(SceneError) as caught:
        read_state(path)
    assert f"{path}:2:16" in str(caught.value) and "not JSON" in str(caught.value)


def test_non_utf8_bytes_are_an_error(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_bytes(b"\xff\xfe{")
    with pytest.raises(SceneError, match="cannot read the scene state"):
        read_state(path)


def test_a_state_of_another_scene_is_refused() -> None:
    state = read_state_of(good_document())
    graph = arm_scene()
    with pytest.raises(SceneError, match="moves frame 'block', which the scene does not"):
        restore_scene(graph.remove("block_top").remove("block"), state)
    joint = {**good_document(), "moved": [{**good_document()["moved"][0], "frame": "elbow"}]}  # type: ignore[index]
    with pytest.raises(SceneError, match="which is a joint"):
        restore_scene(graph, read_state_of(joint))
    bad_parent = {**good_document(), "moved": [{**good_document()["moved"][0], "parent": "x"}]}  # type: ignore[index]
    with pytest.raises(SceneError, match="unknown parent of 'block'"):
        restore_scene(graph, read_state_of(bad_parent))


def read_state_of(document: dict[str, object]):  # type: ignore[no-untyped-def]
    import tempfile

    with tempfile.TemporaryDirectory() as directory:
        path = os.path.join(directory, "s.json")
        Path(path).write_text(json.dumps(document))
        state = read_state(path)
    assert state is not None
    return state
