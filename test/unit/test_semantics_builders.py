"""Operator builders and queries on the SCARA world: each builder extends a fragment
with exactly its segment (a motion that starts where the robot is and ends at the goal,
a reparent that keeps the frame's pose), contacts are allowed and withdrawn, motions
that cannot be found are refinement errors with their colliding frames, bad requests
are semantics errors, and the same attempt gives the same motion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_tmp_fixtures import ARM, cell_position, scara_scene

from tmkit.motion import MotionPlanner, MotionSettings, Orientation, PoseGoal
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent
from tmkit.scene import SceneGraph
from tmkit.semantics import (
    RefinementContext,
    RefinementError,
    SemanticsError,
    allow_touch,
    cartesian,
    end_touch,
    frame,
    frames_of_type,
    motion_to_configuration,
    motion_to_pose,
    nop,
    reparent,
    tf_abs,
    tf_rel,
    transform,
    translate,
    yaw_of,
)
from tmkit.semantics.registry import OperatorCall


@pytest.fixture(scope="module")
def planner() -> MotionPlanner:
    return MotionPlanner()


def start(scene: SceneGraph, planner: MotionPlanner, attempt: str = "test"):
    context = RefinementContext(planner, MotionSettings(verify=False, timeout=2.0))
    context.begin_attempt(attempt)
    op = OperatorCall("PICK-UP", ("a", "table__0__0"), context)
    return nop(scene, scene.variables.default(), op)


def down_at(position) -> np.ndarray:
    return transform(position, rpy=(math.pi, 0.0, 0.0))


def hand_pose(fragment) -> np.ndarray:
    return fragment.final_scene.T_world(ARM.tip, fragment.final_config)


def check_extends(before, after, kind: type) -> None:
    """``after`` is ``before`` plus one segment of ``kind`` that starts where it ended."""
    assert after.records[: len(before.records)] == before.records
    assert len(after.records) == len(before.records) + 1
    record = after.records[-1]
    assert isinstance(record.segment, kind)
    assert record.scene is before.final_scene and record.config == before.final_config
    if isinstance(record.segment, MotionSegment):
        columns = before.final_scene.variables.indices(record.segment.variables)
        np.testing.assert_allclose(record.segment.start, before.final_config.vector[columns])
        np.testing.assert_allclose(record.segment.end, after.final_config.vector[columns])


def test_nop_is_the_empty_fragment_at_the_state(planner: MotionPlanner) -> None:
    scene = scara_scene({"a": (0, 0)})
    fragment = start(scene, planner)
    assert fragment.records == () and fragment.segments == ()
    assert fragment.initial_scene is fragment.final_scene is scene
    bare = nop(scene, scene.variables.default())
    with pytest.raises(SemanticsError, match="has no motion planner"):
        motion_to_pose(bare, ARM, down_at((0.4, 0.0, 0.1)))


def test_motion_to_a_pose_and_to_a_configuration(planner: MotionPlanner) -> None:
    scene = scara_scene({"a": (0, 0)}, posts=[(0.55, 0.2)])
    begin = start(scene, planner)
    goal = down_at((0.35, -0.2, 0.12))
    moved = motion_to_pose(begin, ARM, goal)
    check_extends(begin, moved, MotionSegment)
    np.testing.assert_allclose(hand_pose(moved), goal, atol=2e-3)
    back = motion_to_configuration(moved, ARM, {"lift": 0.2, "j1": 1.0, "j2": -0.5, "j3": 0.0})
    check_extends(moved, back, MotionSegment)
    assert back.final_config["j1"] == pytest.approx(1.0) and back.final_config["lift"] == 0.2
    same = motion_to_configuration(back, ARM, back.final_config)
    assert same.records == back.records  # already there: nothing added


def test_straight_lines_stay_straight(planner: MotionPlanner) -> None:
    scene = scara_scene({})
    above = motion_to_pose(start(scene, planner), ARM, down_at((0.4, 0.1, 0.15)))
    target = down_at((0.4, 0.1, 0.06))
    down = cartesian(above, ARM, target)
    check_extends(above, down, MotionSegment)
    np.testing.assert_allclose(hand_pose(down), target, atol=2e-4)
    up = translate(down, ARM, (0.0, 0.0, 0.05))
    check_extends(down, up, MotionSegment)
    np.testing.assert_allclose(hand_pose(up)[:3, 3], [0.4, 0.1, 0.11], atol=2e-4)
    segment = down.records[-1].segment
    for q in segment.waypoints:
        config = down.final_config.with_vector_at(scene.variables.indices(segment.variables), q)
        x, y, _ = scene.T_world(ARM.tip, config)[:3, 3]
        assert math.hypot(x - 0.4, y - 0.1) < 3e-3


def test_reparent_keeps_the_pose_and_contacts_come_and_go(planner: MotionPlanner) -> None:
    scene = scara_scene({"a": (0, 0)})
    begin = start(scene, planner)
    touching = allow_touch(begin, "a", ARM)
    check_extends(begin, touching, AllowedContacts)  # a segment: execution tells the scene
    assert touching.records[-1].segment == AllowedContacts(allow=(("a", "finger"),))
    assert touching.final_scene.is_allowed("a", "finger")
    assert allow_touch(touching, "a", ARM) is touching  # nothing new: no segment
    held = reparent(touching, "a", ARM.tip)
    check_extends(touching, held, Reparent)
    assert held.records[-1].segment == Reparent("a", "hand")
    assert held.final_scene["a"].parent == "hand"
    np.testing.assert_allclose(tf_abs(held, "a"), tf_abs(begin, "a"), atol=1e-12)
    done = end_touch(held, "a", ARM)
    assert done.records[-1].segment == AllowedContacts(end=(("a", "finger"),))
    assert not done.final_scene.is_allowed("a", "finger")
    assert done.final_scene.allowed_collisions == scene.allowed_collisions
    with pytest.raises(SemanticsError, match="unknown frame 'ghost'"):
        allow_touch(begin, "ghost", ARM)
    with pytest.raises(SemanticsError, match="reparent"):
        reparent(begin, "a", "nowhere")


def test_motion_that_cannot_be_found_is_a_refinement_error(planner: MotionPlanner) -> None:
    i, j = 1, 1
    scene = scara_scene({}, stubs=[(i, j)])
    begin = start(scene, planner)
    x, y = cell_position(i, j)
    with pytest.raises(RefinementError) as caught:
        motion_to_pose(begin, ARM, down_at((x, y, 0.03)))  # inside the stub
    assert any("stub_1_1" in pair for pair in caught.value.colliding_frames)
    assert "stub_1_1" in caught.value.frame_names()
    with pytest.raises(RefinementError, match="motion of 'hand' to a pose"):
        motion_to_pose(begin, ARM, down_at((0.9, 0.5, 0.1)))  # out of reach


def test_a_bad_chain_is_a_semantics_error(planner: MotionPlanner) -> None:
    from tmkit.semantics import Arm

    begin = start(scara_scene({}), planner)
    with pytest.raises(SemanticsError, match="motion request is invalid"):
        motion_to_pose(begin, Arm("table", "hand"), down_at((0.4, 0.0, 0.1)))


def test_the_same_attempt_gives_the_same_motion(planner: MotionPlanner) -> None:
    scene = scara_scene({}, posts=[(0.45, 0.15)])
    goal = PoseGoal(down_at((0.35, 0.3, 0.1)), Orientation.ABOUT_Z)
    first = motion_to_pose(start(scene, planner, "x"), ARM, goal).records[-1].segment
    again = motion_to_pose(start(scene, planner, "x"), ARM, goal).records[-1].segment
    assert first == again


def test_queries() -> None:
    scene = scara_scene({"a": (0, 1), "b": "a"})
    config = scene.variables.default()
    T_a, T_b = tf_abs(scene, "a", config), tf_abs(scene, "b", config)
    np.testing.assert_allclose(tf_rel(scene, "a", "b", config), np.linalg.inv(T_a) @ T_b)
    T_a[0, 0] = 9.0  # a copy: the scene is untouched
    assert tf_abs(scene, "a")[0, 0] == 1.0
    assert [f.name for f in frames_of_type(scene, "moveable")] == ["a", "b"]
    assert frame(scene, "table").isa("surface")
    with pytest.raises(SemanticsError, match="unknown frame"):
        frame(scene, "world")
    with pytest.raises(SemanticsError, match="tf_abs"):
        tf_abs(scene, "ghost")
    T = transform((1.0, 2.0, 3.0), rpy=(0.0, 0.0, math.pi / 2))
    assert yaw_of(T) == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(T[:3, 3], [1.0, 2.0, 3.0])
