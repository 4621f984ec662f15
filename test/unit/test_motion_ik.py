"""Inverse kinematics: solutions reach the pose within tolerance (checked by the scene
graph's own forward kinematics, not the chain's), are collision-free, within the limits
and distinct, repeat with the seed, and honour each kind of orientation goal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_motion_fixtures import ARM, baxter_scene, planar_arm, planar_tip, top_grasp

from tmkit.motion import MotionPlanner, MotionPlanningError, MotionSettings, Orientation, PoseGoal
from tmkit.motion.ik import rotation_vector
from tmkit.motion.space import planning_bounds
from tmkit.scene.collision import CollisionChecker
from tmkit.scene.transforms import axis_angle_matrix, rpy_to_matrix


@pytest.fixture(scope="module")
def planner() -> MotionPlanner:
    return MotionPlanner()


@settings(max_examples=200, deadline=None)
@given(
    axis=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: np.linalg.norm(a) > 1e-3),
    angle=st.floats(0.0, math.pi),
)
def test_rotation_vector_inverts_the_axis_angle_matrix(axis, angle) -> None:
    unit = np.array(axis) / np.linalg.norm(axis)
    R = axis_angle_matrix(tuple(unit), angle)
    vector = rotation_vector(R)
    assert np.linalg.norm(vector) == pytest.approx(angle, abs=1e-6)
    back = np.linalg.norm(vector)
    again = axis_angle_matrix(tuple(vector / back), back) if back > 1e-12 else np.eye(3)
    np.testing.assert_allclose(again, R, atol=1e-6)


def test_the_planar_arm_reaches_positions_exactly(planner: MotionPlanner) -> None:
    scene = planar_arm()
    q0 = scene.variables.default()
    rng = np.random.default_rng(11)
    for _ in range(10):
        radius, angle = rng.uniform(0.2, 0.85), rng.uniform(-math.pi, math.pi)
        T = np.eye(4)
        T[:3, 3] = [radius * math.cos(angle), radius * math.sin(angle), 0.0]
        goal = PoseGoal(T, Orientation.POSITION, position_tolerance=1e-4)
        (found,) = planner.solve_ik(scene, q0, "world", "tip", goal)
        assert np.linalg.norm(planar_tip(found.vector) - T[:3, 3]) <= 1e-4


def test_the_planar_arm_cannot_reach_past_its_length(planner: MotionPlanner) -> None:
    scene = planar_arm()
    T = np.eye(4)
    T[:3, 3] = [1.0, 0.0, 0.0]
    settings = MotionSettings(ik_restarts=8)
    with pytest.raises(MotionPlanningError, match="after 8 descents"):
        planner.solve_ik(scene, scene.variables.default(), "world", "tip", T, settings=settings)


@pytest.mark.parametrize("orientation", list(Orientation))
def test_baxter_solutions_reach_the_pose_and_are_free(
    planner: MotionPlanner, orientation: Orientation
) -> None:
    scene = baxter_scene()
    q0 = scene.variables.default()
    T = top_grasp((0.65, -0.45, 0.05))
    T[:3, :3] = T[:3, :3] @ rpy_to_matrix((0.0, 0.0, 0.7))  # a yaw about the goal's z
    goal = PoseGoal(T, orientation)
    found = planner.solve_ik(scene, q0, *ARM, goal, count=4)
    assert len(found) == 4
    checker = CollisionChecker(scene)
    chain = planner.models.chain(scene, *ARM, q0)
    lower, upper = planning_bounds(scene, chain)
    for config in found:
        T_tip = scene.T_world("end_effector_grasp", config)  # the graph's own FK
        position_error, rotation_error = goal.errors(T_tip)
        assert position_error <= goal.position_tolerance
        assert rotation_error <= goal.rotation_tolerance
        if orientation is Orientation.ABOUT_Z:
            assert np.dot(T_tip[:3, 2], T[:3, 2]) >= math.cos(goal.rotation_tolerance)
        assert not checker.in_collision(config)
        values = config.vector[chain.indices]
        assert np.all(values >= lower) and np.all(values <= upper)
        others = np.delete(config.vector, chain.indices)
        np.testing.assert_array_equal(others, np.delete(q0.vector, chain.indices))
    vectors = [c.vector[chain.indices] for c in found]
    for i in range(len(vectors)):
        for j in range(i):
            assert np.linalg.norm(vectors[i] - vectors[j]) >= 0.05


def test_free_rotation_about_z_finds_more_than_a_fixed_yaw(planner: MotionPlanner) -> None:
    """A top grasp far to the side: fixing the yaw leaves fewer solutions than letting the
    gripper turn about the vertical."""
    scene = baxter_scene()
    q0 = scene.variables.default()
    T = top_grasp((0.45, -0.85, -0.1))
    settings = MotionSettings(ik_restarts=40)
    counts = {}
    for orientation in (Orientation.FULL, Orientation.ABOUT_Z):
        try:
            found = planner.solve_ik(
                scene, q0, *ARM, PoseGoal(T, orientation), count=40, settings=settings
            )
        except MotionPlanningError:
            found = ()
        counts[orientation] = len(found)
    assert counts[Orientation.ABOUT_Z] > counts[Orientation.FULL]


def test_ik_repeats_with_the_seed_and_varies_without(planner: MotionPlanner) -> None:
    scene = baxter_scene()
    q0 = scene.variables.default()
    goal = PoseGoal(top_grasp((0.7, -0.3, 0.0)), Orientation.ABOUT_Z)

    def solve(seed: int) -> list[np.ndarray]:
        found = planner.solve_ik(scene, q0, *ARM, goal, count=5, settings=MotionSettings(seed=seed))
        return [c.vector for c in found]

    first, again, other = solve(3), solve(3), solve(4)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert len(first) == len(again)
    assert any(not np.array_equal(a, b) for a, b in zip(first, other, strict=False))


def test_solutions_in_collision_are_refused_and_named(planner: MotionPlanner) -> None:
    from test_motion_fixtures import box_frame

    scene = baxter_scene().add(box_frame("crate", (0.7, -0.5, 0.0), (0.3, 0.3, 0.3)))
    with pytest.raises(MotionPlanningError) as caught:
        MotionPlanner(MotionSettings(ik_restarts=12)).solve_ik(
            scene, scene.variables.default(), *ARM, top_grasp((0.7, -0.5, 0.0))
        )
    assert "solutions found collide" in str(caught.value)
    assert any("crate" in pair for pair in caught.value.colliding_frames)
