"""The body plan: which frames start bodies, which are fused (with their poses kept),
what counts as the robot, and which contacts are excluded."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.sim_scenes import baxter_scene, gantry_scene

from tmkit.scene.compose import load_scene
from tmkit.sim.layout import BodyKind, plan_bodies

ARTICULATED = """
frame arm_base { translation [0, 0, 0.5]; geometry { shape box; dimension [0.1, 0.1, 0.1]; } }
frame joint1 { parent arm_base; type revolute; axis [0, 0, 1]; limits [-1, 1];
    geometry { shape box; dimension [0.3, 0.02, 0.02]; } }
frame tool { parent joint1; translation [0.15, 0, 0]; }
frame crate { translation [1, 0, 0.1];
    geometry { shape box; dimension [0.2, 0.2, 0.2]; isa moveable; } }
frame lid { parent crate; type revolute; axis [1, 0, 0]; limits [0, 2];
    translation [0, 0, 0.1]; geometry { shape box; dimension [0.2, 0.2, 0.01]; } }
frame handle { parent crate; translation [0.1, 0, 0]; }
frame held { parent tool; translation [0.05, 0, 0];
    geometry { shape sphere; radius 0.02; isa moveable; } }
frame free_joint { type prismatic; axis [0, 0, 1]; limits [0, 1]; }
allow_collision arm_base joint1;
allow_collision crate lid;
allow_collision held tool;
"""


def test_bodies_of_a_mixed_scene(tmp_path: Path) -> None:
    path = tmp_path / "mixed.robray"
    path.write_text(ARTICULATED)
    graph = load_scene([path], load_meshes=False)
    layout = plan_bodies(graph, "moveable", graph.variables.default())
    kinds = {b.name: b.kind for b in layout.bodies}
    assert kinds == {
        "arm_base": BodyKind.STATIC,
        "joint1": BodyKind.LINK,
        "crate": BodyKind.OBJECT,
        "lid": BodyKind.LINK,
        "held": BodyKind.OBJECT,
        "free_joint": BodyKind.LINK,
    }
    assert layout.objects == ("held", "crate")  # scene order: parents first
    # the crate's lid moves but belongs to an object: no grasping with it
    assert layout.body("lid").parent == "crate" and not layout.body("lid").robot
    assert layout.body("joint1").robot and layout.body("free_joint").robot
    assert layout.body_of["tool"] == "joint1" and layout.body_of["handle"] == "crate"
    assert layout.grasp_body("tool") == "joint1" and layout.grasp_body("handle") is None
    # an object in the hand is still a free body, placed where the hand holds it
    held = layout.body("held")
    assert held.parent is None
    np.testing.assert_allclose(held.T_parent_body, graph.T_world("held"))
    # only the robot's own pairs are excluded from contact (not the object's)
    assert layout.excluded == (("arm_base", "joint1"),)
    assert "held" not in layout.robot_frames and "tool" in layout.robot_frames


def test_fused_frames_keep_their_poses_and_geometry(tmp_path: Path) -> None:
    graph = gantry_scene(tmp_path)
    layout = plan_bodies(graph, "moveable", graph.variables.default())
    lift = layout.body("lift")
    frames = dict(lift.frames)
    assert list(frames) == ["lift", "hand", "grasp"]
    np.testing.assert_allclose(frames["grasp"][:3, 3], (0, 0, -0.075))
    assert [g.frame for g in lift.geometry] == ["lift"]
    table = layout.body("table")
    assert table.kind == BodyKind.STATIC and dict(table.frames).keys() == {"table", "cone_marker"}


@pytest.fixture(scope="module")
def baxter_layout():  # type: ignore[no-untyped-def]
    graph = baxter_scene()
    return graph, plan_bodies(graph, "moveable", graph.variables.default())


def test_baxter_bodies(baxter_layout) -> None:  # type: ignore[no-untyped-def]
    graph, layout = baxter_layout
    links = [b.name for b in layout.links]
    assert links == [f.name for f in graph.frames() if f.joint is not None]
    assert all(b.robot for b in layout.links)
    assert {b.name for b in layout.bodies if b.kind == BodyKind.STATIC} == {"base", "table_base"}
    # every frame is carried by exactly one body
    carried = [f for b in layout.bodies for f, _ in b.frames]
    assert sorted(carried) == sorted(graph.names())
    assert "front_table" not in layout.robot_frames and "torso" in layout.robot_frames
    # the SRDF's 397 pairs fall onto fewer distinct body pairs, none inside one body
    assert 50 < len(layout.excluded) < 397
    assert all(a != b for a, b in layout.excluded)
    # the fused bodies' masses add up to the URDF's
    total = sum(b.inertia.mass for b in layout.bodies if b.inertia is not None)
    urdf = sum(f.inertial.mass for f in graph.frames() if f.inertial is not None)
    assert total == pytest.approx(urdf)
