"""The scene node's message conversions: graph <-> SceneGraph message, /tf, markers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tmkit.scene import Mesh, SceneGraph
from tmkit.scene.compose import load_scene

convert = pytest.importorskip("tmkit_scene.convert", reason="needs the built workspace")

SCENE = (
    Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
)


@pytest.fixture(scope="module")
def graph() -> SceneGraph:
    return load_scene([SCENE], load_meshes=False)


def test_scene_message_round_trip(graph: SceneGraph) -> None:
    from builtin_interfaces.msg import Time

    msg = convert.scene_msg(graph, 7, Time(sec=3), "world")
    assert msg.revision == 7 and msg.header.frame_id == "world"
    assert [f.parent for f in msg.frames[:1]] == [""]  # children of the root: empty parent
    finger = next(f for f in msg.frames if f.name == "r_gripper_r_finger_joint")
    assert finger.variable == "r_gripper_l_finger_joint" and finger.multiplier == -1.0
    assert finger.has_limits and finger.upper_limit == 0.0 and finger.effort_limit == 20.0
    back = convert.graph_of(msg)
    assert back.names() == graph.names()
    for frame in graph.frames():
        other = back[frame.name]
        assert other.parent == frame.parent and other.joint == frame.joint
        assert np.allclose(other.T_parent_frame, frame.T_parent_frame, atol=1e-12)
        for a, b in zip(frame.geometry, other.geometry, strict=True):
            assert a.types == b.types and a.visual == b.visual and a.collision == b.collision
            assert np.allclose(a.T_frame_geometry, b.T_frame_geometry, atol=1e-12)
            if not isinstance(a.shape, Mesh):
                assert a.shape == b.shape
    assert back.allowed_collisions == graph.allowed_collisions
    assert list(msg.default_configuration) == list(graph.variables.default().vector)


def test_transforms_follow_the_configuration(graph: SceneGraph) -> None:
    from builtin_interfaces.msg import Time

    q = graph.variables.configuration({"right_e1": 1.0})
    tf = convert.transforms_msg(graph, ["right_e1", "base"], q, Time(), "map")
    e1, base = tf.transforms
    assert e1.header.frame_id == graph.parent("right_e1") and base.header.frame_id == "map"
    assert np.allclose(convert.matrix_of(e1.transform), graph.local_transform("right_e1", q))


def test_markers_cover_visual_geometry(graph: SceneGraph) -> None:
    from builtin_interfaces.msg import Time
    from visualization_msgs.msg import Marker

    markers = convert.markers_msg(graph, Time()).markers
    visual = [(f.name, i) for f in graph.frames() for i, g in enumerate(f.geometry) if g.visual]
    assert [(m.ns, m.id) for m in markers[1:]] == visual
    table = next(m for m in markers if m.ns == "front_table")
    assert table.type == Marker.CUBE and table.scale.z == pytest.approx(0.02)
