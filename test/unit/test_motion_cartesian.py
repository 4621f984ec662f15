"""Straight-line Cartesian motion: the hand follows the line (checked along the timed
trajectory as the controller interpolates it), keeps or turns its orientation as asked,
ends at the target, and blocked, unreachable or discontinuous lines fail clearly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_motion_fixtures import ARM, baxter_scene, box_frame, planar_arm, planar_tip, top_grasp

from tmkit.control.interpolation import TrajectoryInterpolator, TrajectoryPoints
from tmkit.motion import (
    MotionError,
    MotionPlanner,
    MotionPlanningError,
    MotionSettings,
    Orientation,
    PoseGoal,
)
from tmkit.motion.cartesian import LINE_ANGLE_TOLERANCE
from tmkit.motion.ik import rotation_vector
from tmkit.scene.transforms import rpy_to_matrix


@pytest.fixture(scope="module")
def planner() -> MotionPlanner:
    return MotionPlanner()


def trajectory(result, count: int = 300):
    """Configurations along the timed motion, as the controller interpolates it."""
    segment = result.segment
    zeros = np.zeros_like(segment.waypoints)
    interpolator = TrajectoryInterpolator(
        TrajectoryPoints(segment.times, segment.waypoints, zeros, zeros)
    )
    p, v, a = (np.zeros(len(segment.variables)) for _ in range(3))
    for t in np.linspace(0.0, segment.duration, count):
        interpolator.evaluate(float(t), p, v, a)
        yield p.copy()


def distance_to_line(point, a, b) -> float:
    s = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(point - (a + s * (b - a))))


@pytest.fixture(scope="module")
def above_block(planner: MotionPlanner):
    scene = baxter_scene()
    q0 = scene.variables.default()
    block = scene.T_world("block_b", q0)[:3, 3]
    goal = PoseGoal(top_grasp(block + np.array([0.0, 0.0, 0.06])), Orientation.ABOUT_Z)
    return scene, planner.plan_to_pose(scene, q0, *ARM, goal).final


def test_baxter_lifts_along_a_vertical_line(planner: MotionPlanner, above_block) -> None:
    scene, q = above_block
    T0 = scene.T_world("end_effector_grasp", q)
    result = planner.translate(scene, q, *ARM, (0.0, 0.0, 0.1))
    target = T0[:3, 3] + [0.0, 0.0, 0.1]
    settings = MotionSettings()
    config = q
    for values in trajectory(result):
        config = q.with_values(dict(zip(result.segment.variables, values, strict=True)))
        T = scene.T_world("end_effector_grasp", config)
        assert distance_to_line(T[:3, 3], T0[:3, 3], target) <= (
            settings.cartesian_line_tolerance + 1e-4
        )
        turned = np.linalg.norm(rotation_vector(T0[:3, :3].T @ T[:3, :3]))
        assert turned <= LINE_ANGLE_TOLERANCE + 1e-3
    T_end = scene.T_world("end_effector_grasp", result.final)
    assert np.linalg.norm(T_end[:3, 3] - target) <= 1e-4
    steps = math.ceil(0.1 / settings.cartesian_step)
    assert 2 <= len(result.segment.waypoints) < steps + 1  # only the waypoints needed


def test_the_orientation_turns_uniformly_about_one_axis(planner: MotionPlanner) -> None:
    scene = planar_arm()
    q = scene.variables.configuration([0.3, 0.6, -0.4])
    T0 = scene.T_world("tip", q)
    target = T0.copy()
    target[:3, :3] = T0[:3, :3] @ rpy_to_matrix((0.0, 0.0, 0.4))
    target[:3, 3] += [-0.1, 0.05, 0.0]
    result = planner.plan_cartesian(scene, q, "world", "tip", target)
    for values in trajectory(result):
        point = planar_tip(values)
        assert distance_to_line(point, T0[:3, 3], target[:3, 3]) <= 0.002 + 1e-4
    T_end = scene.T_world("tip", result.final)
    assert PoseGoal(target, position_tolerance=2e-4, rotation_tolerance=2e-3).satisfied_by(T_end)


def test_a_blocked_line_fails_naming_the_obstacle(planner: MotionPlanner, above_block) -> None:
    scene, q = above_block
    hand = scene.T_world("end_effector_grasp", q)[:3, 3]
    # A short post 10 cm to the side of the hand, at the fingers' height.
    post = scene.add(box_frame("post", hand + np.array([0.0, 0.1, -0.03]), (0.04, 0.02, 0.05)))
    with pytest.raises(MotionPlanningError) as caught:
        planner.translate(post, q, *ARM, (0.0, 0.2, 0.0))
    message = str(caught.value)
    assert "straight-line motion of 'end_effector_grasp' stops at" in message
    assert "collision" in message
    percent = int(message.split("stops at ")[1].split(" %", maxsplit=1)[0])
    assert 10 <= percent <= 90
    assert any("post" in pair for pair in caught.value.colliding_frames)


def test_a_line_out_of_reach_fails(planner: MotionPlanner) -> None:
    scene = planar_arm()
    q = scene.variables.configuration([0.0, 0.3, 0.3])
    with pytest.raises(MotionPlanningError, match="cannot follow the line"):
        planner.translate(scene, q, "world", "tip", (0.5, 0.0, 0.0))


def test_a_joint_jump_is_a_discontinuity(planner: MotionPlanner) -> None:
    scene = planar_arm()
    q = scene.variables.configuration([0.0, 0.5, 0.5])
    settings = MotionSettings(cartesian_joint_jump=1e-4)
    with pytest.raises(MotionPlanningError, match="would jump"):
        planner.translate(scene, q, "world", "tip", (0.0, 0.05, 0.0), settings=settings)


def test_a_bad_offset_is_a_motion_error(planner: MotionPlanner) -> None:
    scene = planar_arm()
    with pytest.raises(MotionError, match="three finite values"):
        planner.translate(scene, scene.variables.default(), "world", "tip", (0.0, math.nan, 0.0))
