"""URDF and SRDF import: links and joints as frames, limits, mimics, geometry."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tmkit.scene import Box, Cylinder, JointKind, Mesh, SceneGraph, Sphere
from tmkit.scene.compose import load_scene

BAXTER = "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf"
BAXTER_SRDF = "package://example-robot-data/robots/baxter_description/srdf/baxter_manipulation.srdf"

SMALL_URDF = """<?xml version="1.0"?>
<robot name="small">
  <material name="blue"><color rgba="0 0 1 0.5"/></material>
  <link name="world"/>
  <link name="base">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><box size="0.1 0.2 0.3"/></geometry>
      <material name="blue"/></visual>
    <collision><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>
  </link>
  <link name="wheel"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="finger_a"/><link name="finger_b"/><link name="finger_c"/>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="spin" type="continuous"><parent link="base"/><child link="wheel"/>
    <axis xyz="0 0 2"/><limit velocity="3" effort="4"/></joint>
  <joint name="a" type="prismatic"><parent link="base"/><child link="finger_a"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.1" velocity="1" effort="5"/></joint>
  <joint name="b" type="prismatic"><parent link="base"/><child link="finger_b"/>
    <axis xyz="0 1 0"/><limit lower="-0.2" upper="0" velocity="1" effort="5"/>
    <mimic joint="a" multiplier="-2" offset="0"/></joint>
  <joint name="c" type="prismatic"><parent link="base"/><child link="finger_c"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="5"/>
    <mimic joint="b" multiplier="0.5" offset="0.01"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def baxter() -> SceneGraph:
    return load_scene([BAXTER, BAXTER_SRDF], load_meshes=False)


def test_baxter_links_and_joints_become_frames(baxter: SceneGraph) -> None:
    assert len(baxter) == 57 + 56
    assert baxter.parent("base") == "world"
    assert baxter.parent("right_s0") == "right_arm_mount"  # joint under its parent link
    assert baxter.parent("right_upper_shoulder") == "right_s0"  # link under its joint
    assert baxter["right_upper_shoulder"].T_parent_frame == pytest.approx(np.eye(4))
    names = baxter.variables.names
    assert len(names) == 17 and names[0] == "head_pan"
    assert "r_gripper_r_finger_joint" not in names  # a mimic, driven by the left finger


def test_baxter_limits_match_the_urdf(baxter: SceneGraph) -> None:
    s1 = baxter.variables["right_s1"]
    assert (s1.lower, s1.upper, s1.velocity, s1.effort) == (-2.147, 1.047, 1.5, 50.0)
    w2 = baxter.variables["left_w2"]
    assert (w2.lower, w2.upper, w2.velocity, w2.effort) == (-3.059, 3.059, 4.0, 15.0)
    finger = baxter.variables["r_gripper_l_finger_joint"]
    assert (finger.lower, finger.upper) == (0.0, 0.020833)
    mimic = baxter["r_gripper_r_finger_joint"].joint
    assert mimic is not None and mimic.variable == "r_gripper_l_finger_joint"
    assert mimic.multiplier == -1.0


def test_baxter_geometry_and_meshes(baxter: SceneGraph) -> None:
    geometry = [g for f in baxter.frames() for g in f.geometry]
    assert sum(g.visual for g in geometry) == 38 and sum(g.collision for g in geometry) == 41
    assert not any(g.visual and g.collision for g in geometry)
    meshes = [g.shape for g in geometry if isinstance(g.shape, Mesh)]
    assert meshes and all(Path(m.path).is_file() and m.data is None for m in meshes)
    assert all(m.uri.startswith("package://example-robot-data/") for m in meshes)


def test_srdf_pairs_are_allowed(baxter: SceneGraph) -> None:
    assert len(baxter.allowed_collisions) == 397
    assert baxter.is_allowed("collision_head_link_2", "collision_head_link_1")
    assert baxter.metadata.robot_description.lstrip().startswith("<?xml")


def test_a_small_urdf(tmp_path: Path) -> None:
    path = tmp_path / "small.urdf"
    path.write_text(SMALL_URDF)
    graph = load_scene([path])
    assert "world" not in graph  # the link named like the root is the root
    assert graph.parent("fix") == "world"
    spin = graph["spin"].joint
    assert spin is not None and spin.kind is JointKind.REVOLUTE and spin.axis == (0, 0, 1)
    assert spin.limits is not None and spin.limits.lower == -math.inf
    assert spin.limits.velocity == 3.0 and spin.limits.effort == 4.0
    c = graph["c"].joint
    assert c is not None and c.variable == "a"  # mimic of a mimic
    assert c.multiplier == pytest.approx(-1.0) and c.offset == pytest.approx(0.01)
    # a in [0, 0.1]; b = -2a in [-0.2, 0]; c = -a + 0.01 in [-1, 1]
    assert (graph.variables["a"].lower, graph.variables["a"].upper) == (0.0, 0.1)
    visual, collision = graph["base"].geometry
    assert visual.shape == Box((0.1, 0.2, 0.3)) and visual.color == (0, 0, 1)
    assert visual.alpha == 0.5 and visual.T_frame_geometry[2, 3] == pytest.approx(0.1)
    assert collision.shape == Cylinder(0.2, 0.05) and not collision.visual
    assert graph["wheel"].geometry[0].shape == Sphere(0.1)
    inertial = graph["base"].inertial
    assert inertial is not None and inertial.mass == 2.0 and inertial.inertia[3] == 2.0
    q = graph.variables.configuration({"a": 0.05})
    assert graph.T_relative("base", "finger_c", q)[1, 3] == pytest.approx(-0.05 + 0.01)
    assert graph.T_world("base")[:3, 3] == pytest.approx([1, 0, 0])
    assert graph.metadata.robot_description == SMALL_URDF


def test_a_robray_file_can_include_the_robot(tmp_path: Path) -> None:
    (tmp_path / "small.urdf").write_text(SMALL_URDF)
    scene = tmp_path / "scene.robray"
    scene.write_text('include "small.urdf";\nframe tool { parent wheel; translation [0, 0, 1]; }\n')
    graph = load_scene([scene], load_meshes=False)
    assert graph.parent("tool") == "wheel" and graph.metadata.urdf_paths
