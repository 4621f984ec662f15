"""The motion planner's public API on the planar arm and the Baxter: paths found are
collision-free (independent re-check), within limits, start and end where asked, are
timed within the limits and repeat with the seed; impossible requests fail with the
colliding frames; attached objects move with the gripper; cancel stops a plan fast."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from test_motion_fixtures import ARM, baxter_scene, box_frame, planar_arm, top_grasp

from tmkit.motion import (
    PLANNER_NAMES,
    CancelToken,
    MotionCancelledError,
    MotionError,
    MotionPlanner,
    MotionPlanningError,
    MotionSettings,
    Orientation,
    PoseGoal,
    verify_segment,
)
from tmkit.motion.timing import QUINTIC_PEAK_VELOCITY
from tmkit.scene import SceneGraph

FINGERS = ("r_gripper_l_finger", "r_gripper_l_finger_tip", "r_gripper_r_finger")
FINGERS += ("r_gripper_r_finger_tip",)


@pytest.fixture(scope="module")
def planner() -> MotionPlanner:
    return MotionPlanner()


@pytest.fixture(scope="module")
def baxter() -> SceneGraph:
    return baxter_scene()


def check_motion(scene: SceneGraph, config, result, planner: MotionPlanner) -> None:
    """The properties every returned motion has."""
    segment = result.segment
    columns = scene.variables.indices(segment.variables)
    np.testing.assert_allclose(segment.start, config.vector[columns], atol=1e-12)
    np.testing.assert_allclose(result.final.vector[columns], segment.end)
    assert np.all(segment.waypoints >= scene.variables.lower[columns] - 1e-12)
    assert np.all(segment.waypoints <= scene.variables.upper[columns] + 1e-12)
    report = verify_segment(scene, config, segment, models=planner.models)
    assert report.ok, report.failure
    assert report.largest_step <= 0.01 + 1e-12
    times = segment.times
    assert times is not None and times[0] == 0.0 and np.all(np.diff(times) > 0.0)
    v_max = np.array([scene.variables[n].velocity or 1.0 for n in segment.variables])
    peak = QUINTIC_PEAK_VELOCITY * np.abs(np.diff(segment.waypoints, axis=0))
    peak /= np.diff(times)[:, None]
    assert np.all(peak <= v_max * (1 + 1e-9))


# ---------------------------------------------------------------------- planar arm
def test_planar_arm_goes_around_a_post(planner: MotionPlanner) -> None:
    scene = planar_arm([("post", (0.5, 0.25, 0.0), (0.1, 0.1, 0.2))])
    start = scene.variables.configuration([0.0, 0.0, 0.0])
    goal = {"j0": 1.2, "j1": -0.3, "j2": 0.2}
    result = planner.plan_to_configuration(scene, start, "world", "tip", goal)
    check_motion(scene, start, result, planner)
    np.testing.assert_allclose(result.segment.end, [1.2, -0.3, 0.2])
    assert len(result.segment.waypoints) >= 3  # the straight line hits the post


def test_a_joint_goal_in_collision_fails_with_its_frames(planner: MotionPlanner) -> None:
    scene = planar_arm([("post", (0.45, 0.0, 0.0), (0.1, 0.1, 0.2))])
    start = scene.variables.configuration([1.0, 0.0, 0.0])
    with pytest.raises(MotionPlanningError) as caught:
        planner.plan_to_configuration(scene, start, "world", "tip", [0.0, 0.0, 0.0])
    assert ("link1_body", "post") in caught.value.colliding_frames
    assert "in collision" in str(caught.value)


def test_a_start_in_collision_fails_with_its_frames(planner: MotionPlanner) -> None:
    scene = planar_arm([("post", (0.45, 0.0, 0.0), (0.1, 0.1, 0.2))])
    start = scene.variables.configuration([0.0, 0.0, 0.0])
    with pytest.raises(MotionPlanningError) as caught:
        planner.plan_to_configuration(scene, start, "world", "tip", [1.0, 0.0, 0.0])
    assert caught.value.colliding_frames == (("link1_body", "post"),)


def test_bad_joint_goals_are_motion_errors_naming_the_variables(planner: MotionPlanner) -> None:
    scene = planar_arm()
    start = scene.variables.default()
    with pytest.raises(MotionError) as caught:
        planner.plan_to_configuration(scene, start, "world", "tip", {"elbow": 1.0})
    assert caught.value.expected == "one of: j0, j1, j2"
    with pytest.raises(MotionError, match="has 3 values, not 2"):
        planner.plan_to_configuration(scene, start, "world", "tip", [0.0, 1.0])
    with pytest.raises(MotionPlanningError, match="outside the joint limits of j1"):
        planner.plan_to_configuration(scene, start, "world", "tip", {"j1": 4.0})
    with pytest.raises(MotionError, match="no joints"):
        planner.plan_to_configuration(scene, start, "link2", "tip", {})


def test_an_unknown_planner_lists_the_valid_names() -> None:
    with pytest.raises(MotionError) as caught:
        MotionSettings(planner="RRTconnect")
    assert "unknown motion planner 'RRTconnect'" in str(caught.value)
    assert caught.value.expected is not None and "RRTConnect" in caught.value.expected


def test_the_same_seed_gives_the_same_path(planner: MotionPlanner) -> None:
    scene = planar_arm([("post", (0.5, 0.25, 0.0), (0.1, 0.1, 0.2))])
    start = scene.variables.configuration([0.0, 0.0, 0.0])
    goal = [1.2, -0.3, 0.2]

    def plan(seed: int) -> np.ndarray:
        settings = MotionSettings(seed=seed, simplify=False)
        result = planner.plan_to_configuration(
            scene, start, "world", "tip", goal, settings=settings
        )
        return np.array(result.segment.waypoints)

    first, again, other = plan(5), plan(5), plan(6)
    assert np.array_equal(first, again)
    assert first.shape != other.shape or not np.array_equal(first, other)


def impossible(planner: MotionPlanner, token: CancelToken, settings: MotionSettings) -> None:
    """A joint goal behind a post the first link cannot pass (no wrap-around)."""
    scene = planar_arm([("post", (0.2, 0.0, 0.0), (0.05, 0.05, 0.2))])
    start = scene.variables.configuration([1.0, 0.0, 0.0])
    planner.plan_to_configuration(
        scene, start, "world", "tip", [-1.0, 0.0, 0.0], settings=settings, cancel=token
    )


@pytest.mark.parametrize("name", PLANNER_NAMES)
def test_cancel_stops_planning(planner: MotionPlanner, name: str) -> None:
    token = CancelToken()
    cancelled_at: list[float] = []

    def cancel() -> None:
        time.sleep(0.3)
        cancelled_at.append(time.monotonic())
        token.cancel()

    thread = threading.Thread(target=cancel)
    thread.start()
    with pytest.raises(MotionCancelledError):
        impossible(planner, token, MotionSettings(planner=name, timeout=20.0))
    stopped = time.monotonic()
    thread.join()
    # Well before the 20 s budget; how fast (goal 0.1 s, measured ~3 ms) is
    # bench/bench_motion.py's figure: a loaded machine delays threads, not the cancel.
    assert stopped - cancelled_at[0] < 2.0


def test_an_impossible_goal_times_out_with_the_colliding_frames(planner: MotionPlanner) -> None:
    with pytest.raises(MotionPlanningError) as caught:
        impossible(planner, CancelToken(), MotionSettings(timeout=0.5))
    assert "found no motion" in str(caught.value)
    assert any("post" in pair for pair in caught.value.colliding_frames)


def test_a_cancelled_token_stops_before_planning(planner: MotionPlanner) -> None:
    token = CancelToken()
    token.cancel()
    with pytest.raises(MotionCancelledError):
        impossible(planner, token, MotionSettings())


# ---------------------------------------------------------------------- Baxter
@pytest.fixture(scope="module")
def pregrasp(baxter: SceneGraph, planner: MotionPlanner):
    q0 = baxter.variables.default()
    block = baxter.T_world("block_a", q0)[:3, 3]
    goal = PoseGoal(top_grasp(block + np.array([0.0, 0.0, 0.08])), Orientation.ABOUT_Z)
    return q0, goal, planner.plan_to_pose(baxter, q0, *ARM, goal)


def test_baxter_reaches_above_a_block(baxter: SceneGraph, planner: MotionPlanner, pregrasp) -> None:
    q0, goal, result = pregrasp
    check_motion(baxter, q0, result, planner)
    joints = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
    assert result.segment.variables == tuple(f"right_{j}" for j in joints)
    assert goal.satisfied_by(baxter.T_world("end_effector_grasp", result.final))
    assert result.statistics.goal_states >= 1 and result.statistics.validity_checks > 0


def test_baxter_grasps_a_block_with_finger_contacts_allowed(
    baxter: SceneGraph, planner: MotionPlanner
) -> None:
    q0 = baxter.variables.default()
    block = baxter.T_world("block_b", q0)[:3, 3]
    goal = PoseGoal(top_grasp(block), Orientation.ABOUT_Z)
    with pytest.raises(MotionPlanningError) as caught:  # the closed fingers hit the block
        planner.plan_to_pose(baxter, q0, *ARM, goal)
    assert {"block_b"} & {n for pair in caught.value.colliding_frames for n in pair}
    allowed = baxter
    for finger in FINGERS:
        allowed = allowed.allow_collision("block_b", finger)
    result = planner.plan_to_pose(allowed, q0, *ARM, goal)
    check_motion(allowed, q0, result, planner)
    assert goal.satisfied_by(allowed.T_world("end_effector_grasp", result.final))


def test_a_goal_inside_an_obstacle_fails_naming_it(
    baxter: SceneGraph, planner: MotionPlanner
) -> None:
    scene = baxter.add(box_frame("crate", (0.7, -0.5, 0.0), (0.3, 0.3, 0.3)))
    q0 = scene.variables.default()
    with pytest.raises(MotionPlanningError) as caught:
        planner.plan_to_pose(scene, q0, *ARM, top_grasp((0.7, -0.5, 0.0)))
    assert "collide" in str(caught.value)
    assert any("crate" in pair for pair in caught.value.colliding_frames)


def test_an_unreachable_goal_fails(baxter: SceneGraph, planner: MotionPlanner) -> None:
    q0 = baxter.variables.default()
    settings = MotionSettings(ik_restarts=10)
    with pytest.raises(MotionPlanningError, match="out of reach"):
        planner.plan_to_pose(baxter, q0, *ARM, top_grasp((2.0, -0.5, 0.0)), settings=settings)


def test_a_held_block_moves_with_the_gripper_and_collides(
    baxter: SceneGraph, planner: MotionPlanner, pregrasp
) -> None:
    _, _, above = pregrasp
    # The block held at the grasp frame, touching the fingers (as a grasp allows).
    held = baxter.replace(baxter["block_a"].moved("end_effector_grasp", np.eye(4)))
    for finger in FINGERS:
        held = held.allow_collision("block_a", finger)
    T_grasp_block = np.eye(4)
    # Down to 2 cm above the table's top, on free table: the fingertips clear it, the
    # held block (2.5 cm below the grasp frame) does not.
    q = above.final
    table_top = baxter.T_world("front_table", q)[2, 3] + 0.01
    low = top_grasp((0.7, -0.1 - 0.3, table_top + 0.02))
    low_goal = PoseGoal(low, Orientation.ABOUT_Z)
    free = planner.solve_ik(baxter, q, *ARM, low_goal)[0]  # not holding: reachable
    assert baxter.T_world("end_effector_grasp", free)[2, 3] == pytest.approx(low[2, 3], abs=2e-3)
    with pytest.raises(MotionPlanningError) as caught:
        planner.plan_to_pose(held, q, *ARM, low_goal)
    assert ("block_a", "front_table") in caught.value.colliding_frames
    # A motion that is possible carries the block along at the same grasp.
    result = planner.translate(held, q, *ARM, (0.0, 0.1, 0.05))
    for row in result.segment.waypoints:
        config = q.with_values(dict(zip(result.segment.variables, row, strict=True)))
        T = np.linalg.inv(held.T_world("end_effector_grasp", config)) @ held.T_world(
            "block_a", config
        )
        np.testing.assert_allclose(T, T_grasp_block, atol=1e-9)
    # Allowed pairs are honoured: allow the block on the table and the low pose is fine.
    relaxed = held.allow_collision("block_a", "front_table")
    assert planner.solve_ik(relaxed, q, *ARM, low_goal)


def test_motions_can_skip_verification_and_simplification(
    baxter: SceneGraph, planner: MotionPlanner, pregrasp
) -> None:
    q0, goal, _ = pregrasp
    settings = MotionSettings(verify=False, simplify=False, velocity_scale=0.5)
    result = planner.plan_to_pose(baxter, q0, *ARM, goal, settings=settings)
    assert result.statistics.verify_time == 0.0 and result.statistics.simplify_time == 0.0
    assert goal.satisfied_by(baxter.T_world("end_effector_grasp", result.final))


def test_a_goal_already_met_is_a_motion_of_one_waypoint(
    baxter: SceneGraph, planner: MotionPlanner
) -> None:
    q0 = baxter.variables.default()
    T = baxter.T_world("end_effector_grasp", q0)
    result = planner.plan_to_pose(baxter, q0, *ARM, T)
    assert result.segment.waypoints.shape == (1, 7) and result.segment.duration == 0.0
    assert math.isclose(result.statistics.path_length, 0.0)


@pytest.mark.parametrize("name", ["RRTConnect", "SBL"])
def test_baxter_plans_repeat_with_the_seed(baxter: SceneGraph, name: str) -> None:
    """The whole request — IK restarts, planning, simplification — repeats exactly with
    the same seed, even with other plans (other seeds) made in between."""
    q0 = baxter.variables.default()
    goal = PoseGoal(top_grasp((0.65, -0.5, 0.0)), Orientation.ABOUT_Z)

    def plan(seed: int) -> np.ndarray:
        settings = MotionSettings(planner=name, seed=seed)
        return MotionPlanner(settings).plan_to_pose(baxter, q0, *ARM, goal).segment.waypoints

    first = plan(11)
    other = plan(12)
    again = plan(11)
    assert np.array_equal(first, again)
    assert first.shape != other.shape or not np.array_equal(first, other)


def test_a_motion_failing_the_recheck_is_planned_again_finer(planner: MotionPlanner) -> None:
    """At a coarse resolution (0.3 rad: the tip moves 27 cm between checks) OMPL takes the
    straight line through a 4 mm sheet; the 1 cm re-check refuses it, and the motion is
    planned again at a quarter of the resolution, around the sheet."""
    scene = planar_arm([("sheet", (0.75, 0.0, 0.0), (0.1, 0.004, 0.2))])
    start = scene.variables.configuration([-0.5, 0.0, 0.0])
    settings = MotionSettings(resolution=0.3)
    result = planner.plan_to_configuration(
        scene, start, "world", "tip", [0.5, 0.0, 0.0], settings=settings
    )
    assert result.statistics.attempts == 2
    assert verify_segment(scene, start, result.segment).ok
    unverified = planner.plan_to_configuration(
        scene, start, "world", "tip", [0.5, 0.0, 0.0], settings=settings.with_(verify=False)
    )
    assert not verify_segment(scene, start, unverified.segment).ok  # what was refused
