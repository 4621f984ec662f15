"""Collision checks: allowed pairs, attached objects moving with their new parent,
contact tolerance, every shape, and reuse of coal geometry after a change."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tmkit.scene import Frame, Joint, JointKind, SceneGraph
from tmkit.scene.collision import CollisionChecker
from tmkit.scene.compose import load_scene
from tmkit.scene.geometry import Box, Cone, Cylinder, Geometry, Grid, Sphere
from tmkit.scene.transforms import from_translation_rpy

SCENES = Path(__file__).resolve().parents[2] / "config" / "scenes" / "baxter"
BAXTER = "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf"


@pytest.fixture(scope="module")
def scene() -> SceneGraph:
    return load_scene([SCENES / "baxter-blocks.robray"])


@pytest.fixture(scope="module")
def checker(scene: SceneGraph) -> CollisionChecker:
    return CollisionChecker(scene)


def test_the_standard_scene_is_free_at_rest(scene: SceneGraph, checker: CollisionChecker) -> None:
    q = scene.variables.default()
    assert not checker.in_collision(q)
    assert checker.colliding_pairs(q) == ()
    assert checker.pair_count > 500


def test_without_the_srdf_the_robot_touches_itself_until_allowed() -> None:
    robot = load_scene([BAXTER])
    checker = CollisionChecker(robot)
    q = robot.variables.default()
    contacts = checker.colliding_pairs(q)
    assert contacts and checker.in_collision(q)
    relaxed = checker.allowing_contacts_at(q)
    assert not relaxed.in_collision(q) and relaxed.colliding_pairs(q) == ()
    assert all(relaxed.graph.is_allowed(a, b) for a, b in contacts)


def test_a_box_at_the_gripper_collides_and_the_pair_is_named(scene: SceneGraph) -> None:
    q = scene.variables.default()
    T = scene.T_world("right_gripper", q)
    box = Frame("obstacle", "world", T, geometry=(Geometry(Box((0.2, 0.2, 0.2))),))
    checker = CollisionChecker(scene.add(box))
    assert checker.in_collision(q)
    pairs = checker.colliding_pairs(q)
    assert pairs and all("obstacle" in pair for pair in pairs)
    assert any(
        other.startswith(("r_gripper", "right_"))
        for pair in pairs
        for other in pair
        if other != "obstacle"
    )


def test_an_attached_object_moves_with_its_new_parent(
    scene: SceneGraph, checker: CollisionChecker
) -> None:
    q0 = scene.variables.default()
    held = scene.reparent("block_a", "end_effector_grasp", q0)
    q1 = q0.with_values({"right_s0": -0.5, "right_e1": 0.8})
    T_block_q1 = held.T_world("block_a", q1)
    assert not np.allclose(T_block_q1, scene.T_world("block_a", q1))
    wall = Frame("wall", "world", T_block_q1, geometry=(Geometry(Box((0.1, 0.1, 0.1))),))
    with_wall = checker.for_graph(held.add(wall))
    assert ("block_a", "wall") in with_wall.colliding_pairs(q1)
    assert "wall" not in {n for p in with_wall.colliding_pairs(q0) for n in p}
    # in the old graph the block stayed on the table: the wall there hits nothing
    unattached = checker.for_graph(scene.add(wall))
    assert ("block_a", "wall") not in unattached.colliding_pairs(q1)


def test_coal_geometry_is_reused_for_a_derived_graph(
    scene: SceneGraph, checker: CollisionChecker
) -> None:
    held = scene.reparent("block_b", "end_effector_grasp")
    derived = checker.for_graph(held)
    shared = [key for key in checker._coal if key in derived._coal]
    assert len(shared) == len(checker._coal)
    assert all(derived._coal[key][1] is checker._coal[key][1] for key in shared)


def moving_pair(shape: Geometry, gap: float) -> tuple[CollisionChecker, SceneGraph]:
    """A fixed 0.2 m cube at the origin and ``shape`` on a prismatic joint along x,
    placed ``gap`` m beyond the cube's face (gap < 0 penetrates)."""
    frames = [
        Frame("cube", "world", geometry=(Geometry(Box((0.2, 0.2, 0.2))),)),
        Frame(
            "slider",
            "world",
            from_translation_rpy((0.1 + gap, 0, 0)),
            Joint(JointKind.PRISMATIC, (1, 0, 0), "x"),
        ),
        Frame("thing", "slider", geometry=(shape,)),
    ]
    graph = SceneGraph.from_frames(frames)
    return CollisionChecker(graph), graph


@pytest.mark.parametrize(
    ("shape", "near_face"),
    [
        (Geometry(Box((0.1, 0.1, 0.1))), 0.05),
        (Geometry(Sphere(0.05)), 0.05),
        (Geometry(Cylinder(0.3, 0.05)), 0.05),
        (Geometry(Grid((0.1, 0.1), (0.01, 0.01), 0.02)), 0.05),
        (Geometry(Cone(0.2, 0.05, 0.0), from_translation_rpy((0, 0, -0.1))), 0.05),
    ],
)
def test_each_shape_touching_is_free_and_overlapping_collides(
    shape: Geometry, near_face: float
) -> None:
    checker, graph = moving_pair(shape, near_face)  # touching the face exactly
    assert not checker.in_collision([0.0])
    assert checker.in_collision([-0.002])  # 2 mm in: beyond the 0.1 mm tolerance
    assert checker.colliding_pairs([-0.002]) == (("cube", "thing"),)
    assert not checker.in_collision([0.05])
    allowed = checker.for_graph(graph.allow_collision("thing", "cube"))
    assert not allowed.in_collision([-0.05])


def test_geometry_without_collision_flag_is_ignored() -> None:
    checker, _ = moving_pair(Geometry(Box((0.1, 0.1, 0.1)), collision=False), 0.05)
    assert checker.pair_count == 0 and not checker.in_collision([-0.05])
