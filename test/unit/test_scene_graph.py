"""The persistent scene graph: structure, poses, sharing, reparenting, and errors."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.scene import Frame, Joint, JointKind, Limits, SceneError, SceneGraph
from tmkit.scene.geometry import Box, Geometry
from tmkit.scene.transforms import from_translation_rpy


def arm_scene(extra_objects: int = 0) -> SceneGraph:
    """A two-joint arm on a base, a gripper, a table and blocks."""
    frames = [
        Frame("base", "world", from_translation_rpy((0, 0, 0.5))),
        Frame(
            "shoulder",
            "base",
            from_translation_rpy((0, 0, 0.1)),
            Joint(JointKind.REVOLUTE, (0, 0, 1), "shoulder", limits=Limits(-2, 2)),
        ),
        Frame(
            "elbow",
            "shoulder",
            from_translation_rpy((0.4, 0, 0), (0.3, 0, 0)),
            Joint(JointKind.REVOLUTE, (0, 1, 0), "elbow", limits=Limits(-1, 1)),
        ),
        Frame(
            "slide",
            "elbow",
            from_translation_rpy((0.3, 0, 0)),
            Joint(JointKind.PRISMATIC, (1, 0, 0), "slide", offset=0.01, limits=Limits(0, 0.1)),
        ),
        Frame(
            "finger_mimic",
            "elbow",
            from_translation_rpy((0.3, 0.02, 0)),
            Joint(
                JointKind.PRISMATIC, (0, 1, 0), "slide", multiplier=-1.0, limits=Limits(-0.08, 0)
            ),
        ),
        Frame("gripper", "slide", from_translation_rpy((0.05, 0, 0), (0, math.pi / 2, 0))),
        Frame(
            "table",
            "world",
            from_translation_rpy((0.6, 0, 0.2)),
            geometry=(Geometry(Box((1.0, 1.0, 0.02)), types=frozenset({"surface"})),),
        ),
        Frame(
            "block",
            "table",
            from_translation_rpy((0.1, 0.1, 0.035), (0, 0, 0.4)),
            geometry=(Geometry(Box((0.05, 0.05, 0.05)), types=frozenset({"moveable"})),),
        ),
        Frame("block_top", "block", from_translation_rpy((0, 0, 0.025))),
    ]
    for i in range(extra_objects):
        frames.append(Frame(f"object_{i}", "table", from_translation_rpy((i * 1e-3, 0, 0.1))))
    return SceneGraph.from_frames(frames, allowed=[("table", "block")])


configurations = st.tuples(st.floats(-2, 2), st.floats(-1, 1), st.floats(0, 0.08))


def test_frames_come_parents_first_and_queries_answer() -> None:
    graph = arm_scene()
    order = graph.order
    for frame in graph.frames():
        if frame.parent != "world":
            assert order.index(frame.parent) < order.index(frame.name)
    assert graph.children("world") == ("base", "table")
    assert graph.ancestors("gripper") == ("slide", "elbow", "shoulder", "base", "world")
    assert graph.chain("base", "gripper") == ("shoulder", "elbow", "slide", "gripper")
    assert [f.name for f in graph.frames_of_type("moveable")] == ["block"]
    assert graph.is_static("block_top") and not graph.is_static("gripper")
    assert graph.is_allowed("block", "table")


def test_variables_are_shared_by_mimic_joints_with_converted_limits() -> None:
    table = arm_scene().variables
    assert table.names == ("shoulder", "elbow", "slide")
    slide = table["slide"]
    # slide: [0, 0.1] - offset 0.01 = [-0.01, 0.09]; the mimic (-1): [0, 0.08]
    assert slide.lower == pytest.approx(0.0) and slide.upper == pytest.approx(0.08)


def test_mimic_joint_moves_by_the_multiplier() -> None:
    graph = arm_scene()
    q = graph.variables.configuration({"slide": 0.05})
    moved = graph.T_relative("elbow", "finger_mimic", q)[:3, 3]
    assert moved == pytest.approx([0.3, 0.02 - 0.05, 0])
    slide = graph.T_relative("elbow", "slide", q)[:3, 3]
    assert slide == pytest.approx([0.3 + 0.05 + 0.01, 0, 0])


@settings(max_examples=60, deadline=None)
@given(configurations, st.sampled_from(["gripper", "elbow", "base", "world"]))
def test_reparent_keeps_the_absolute_pose_and_leaves_the_old_graph(values, new_parent) -> None:
    graph = arm_scene()
    q = graph.variables.configuration(list(values))
    before = graph.T_world("block", q)
    top_before = graph.T_world("block_top", q)
    moved = graph.reparent("block", new_parent, q)
    assert moved["block"].parent == new_parent
    assert np.allclose(moved.T_world("block", q), before, atol=1e-12)
    assert np.allclose(moved.T_world("block_top", q), top_before, atol=1e-12)  # subtree moves
    assert graph["block"].parent == "table"  # the old graph is unchanged
    assert np.allclose(graph.T_world("block", q), before)
    assert "block" in moved.children(new_parent) and "block" not in moved.children("table")


def test_a_change_shares_every_other_frame_and_all_geometry() -> None:
    graph = arm_scene()
    moved = graph.reparent("block", "gripper")
    for name in graph.names():
        if name != "block":
            assert moved[name] is graph[name]
    assert moved["block"].geometry[0] is graph["block"].geometry[0]
    assert moved.variables is graph.variables  # derived data carried over
    assert moved.allowed_collisions is graph.allowed_collisions


def test_reparent_memory_does_not_grow_with_the_scene() -> None:
    def allocated(n: int) -> int:
        graph = arm_scene(extra_objects=n)
        graph.variables  # noqa: B018 - computed once, carried over by the change
        tracemalloc.start()
        start = tracemalloc.get_traced_memory()[0]
        moved = graph.reparent("block", "gripper")
        used = tracemalloc.get_traced_memory()[0] - start
        tracemalloc.stop()
        assert moved["object_0"] is graph["object_0"]
        return used

    small, large = allocated(10), allocated(5000)
    assert large < small + 4000


def test_reparent_refuses_joints_unknown_frames_and_cycles() -> None:
    graph = arm_scene()
    with pytest.raises(SceneError, match="only fixed frames can be reparented") as error:
        graph.reparent("elbow", "table")
    assert "block" in str(error.value)  # lists fixed frames
    with pytest.raises(SceneError, match="unknown frame 'blok'") as error:
        graph.reparent("blok", "table")
    assert "block" in str(error.value)
    with pytest.raises(SceneError, match="unknown new parent of 'block' 'tabel'"):
        graph.reparent("block", "tabel")
    with pytest.raises(SceneError, match="would make a cycle") as error:
        graph.reparent("block", "block_top")
    message = str(error.value)
    assert "expected one of:" in message and "table" in message and "block_top," not in message
    with pytest.raises(SceneError, match="the frame itself"):
        graph.reparent("block", "block")


def test_add_remove_replace() -> None:
    graph = arm_scene()
    grown = graph.add(Frame("cup", "table", from_translation_rpy((0.2, 0, 0.05))))
    assert "cup" in grown and "cup" not in graph and grown.children("table")[-1] == "cup"
    with pytest.raises(SceneError, match="duplicate frame 'cup'"):
        grown.add(Frame("cup", "world"))
    with pytest.raises(SceneError, match="unknown parent frame of 'mug'"):
        graph.add(Frame("mug", "shelf"))
    with pytest.raises(SceneError, match="has children"):
        graph.remove("block")
    smaller = graph.remove("block_top").remove("block")
    assert "block" not in smaller and not smaller.allowed_collisions
    assert graph.is_allowed("table", "block")
    replaced = graph.replace(graph["block"].moved("world", np.eye(4)))
    assert replaced.parent("block") == "world" and graph.parent("block") == "table"


def test_from_frames_reports_bad_structure() -> None:
    with pytest.raises(SceneError, match="duplicate frame 'a'"):
        SceneGraph.from_frames([Frame("a", "world"), Frame("a", "world")])
    with pytest.raises(SceneError, match="unknown parent frame 'c' of frame 'b'") as error:
        SceneGraph.from_frames([Frame("a", "world"), Frame("b", "c")])
    assert "expected one of: a, world" in str(error.value)
    with pytest.raises(SceneError, match="cycle"):
        SceneGraph.from_frames([Frame("a", "b"), Frame("b", "a")])
    with pytest.raises(SceneError, match="name of the global root"):
        SceneGraph.from_frames([Frame("world", "world")])
    with pytest.raises(SceneError, match="unknown frame 'z'"):
        SceneGraph.from_frames([Frame("a", "world")], allowed=[("a", "z")])


def test_configuration_errors_and_updates() -> None:
    table = arm_scene().variables
    q = table.default()
    assert q.vector.tolist() == [0.0, 0.0, 0.0]
    q2 = q.with_values({"elbow": 0.5})
    assert q2["elbow"] == 0.5 and q["elbow"] == 0.0
    with pytest.raises(SceneError, match="unknown configuration variable 'knee'") as error:
        q.with_values({"knee": 1.0})
    assert "elbow" in str(error.value)
    with pytest.raises(SceneError, match="has 3 values, not 2"):
        table.configuration([1.0, 2.0])
    indices = table.indices(["slide", "shoulder"])
    assert q.with_vector_at(indices, [0.05, 1.0]).as_dict() == {
        "shoulder": 1.0,
        "elbow": 0.0,
        "slide": 0.05,
    }
    assert not q.vector.flags.writeable
    assert table.within_limits([0, 0, 0.05]) and not table.within_limits([3, 0, 0])
