"""The planner node's message conversions: the scene node's scene becomes a planning
scene that reuses the domain's geometry (mesh data included) and follows reparents;
start joint states, plans, statistics, feedback and outcome codes convert faithfully."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tmkit.plan.model import (
    AllowedContacts,
    MotionSegment,
    PlanStep,
    Reparent,
    StartConfiguration,
    TaskMotionPlan,
)
from tmkit.scene import SceneGraph
from tmkit.scene.compose import load_scene
from tmkit.tmp import Outcome, Phase, Progress, TmpStatistics

convert = pytest.importorskip("tmkit_planner.convert", reason="needs the built workspace")
scene_convert = pytest.importorskip("tmkit_scene.convert", reason="needs the built workspace")

SCENE = (
    Path(__file__).resolve().parents[2] / "config" / "domains" / "sussman" / "sussman-start.robray"
)


@pytest.fixture(scope="module")
def reference() -> SceneGraph:
    return load_scene([SCENE])


def message(graph: SceneGraph, revision: int = 3):
    from builtin_interfaces.msg import Time

    return scene_convert.scene_msg(graph, revision, Time(sec=1), "world")


def test_the_scene_nodes_scene_reuses_the_domain_geometry(reference: SceneGraph) -> None:
    from tmkit.scene.collision import CollisionChecker

    graph = convert.scene_of(message(reference), reference)
    assert graph.names() == reference.names()
    assert graph.allowed_collisions == reference.allowed_collisions
    for frame in reference.frames():
        other = graph[frame.name]
        assert other.parent == frame.parent and other.joint == frame.joint
        assert other.geometry is frame.geometry  # the same objects, meshes with their data
        np.testing.assert_allclose(other.T_parent_frame, frame.T_parent_frame, atol=1e-12)
    q = graph.variables.default()
    assert CollisionChecker(graph).in_collision(q.vector) == CollisionChecker(
        reference
    ).in_collision(q.vector)


def test_a_reparented_object_is_where_the_scene_node_has_it(reference: SceneGraph) -> None:
    q = reference.variables.default()
    moved = reference.reparent("block_c", "block_b", q)
    graph = convert.scene_of(message(moved), reference)
    assert graph["block_c"].parent == "block_b"
    np.testing.assert_allclose(
        graph.T_world("block_c", q), reference.T_world("block_c", q), atol=1e-9
    )
    assert graph["block_c"].geometry is reference["block_c"].geometry


def test_an_unknown_mesh_is_an_invalid_start(reference: SceneGraph) -> None:
    msg = message(reference)
    frame = next(f for f in msg.frames if f.name == "block_a")
    mesh = next(g for f in msg.frames for g in f.geometry if g.shape == g.MESH)
    frame.geometry = [mesh]
    with pytest.raises(convert.RequestError) as caught:
        convert.scene_of(msg, reference)
    assert caught.value.code == convert.R.INVALID_START and "block_a" in caught.value.message


def test_start_joint_states(reference: SceneGraph) -> None:
    from sensor_msgs.msg import JointState

    base = reference.variables.default()
    msg = JointState(name=["right_s0", "r_gripper_r_finger_joint"], position=[0.3, -0.01])
    config = convert.start_of(msg, reference, base, strict=True)
    assert config["right_s0"] == 0.3  # the mimic joint is a joint, not a variable: skipped
    other = JointState(name=["right_s0", "someone_elses_joint"], position=[0.2, 1.0])
    assert convert.start_of(other, reference, base, strict=False)["right_s0"] == 0.2
    for bad, code in [
        (JointState(name=["someone_elses_joint"], position=[1.0]), convert.R.UNKNOWN_OBJECT),
        (JointState(name=["right_s0"], position=[float("inf")]), convert.R.INVALID_GOAL),
        (JointState(name=["right_s0", "right_s1"], position=[0.1]), convert.R.INVALID_GOAL),
    ]:
        with pytest.raises(convert.RequestError) as caught:
            convert.start_of(bad, reference, base, strict=True)
        assert caught.value.code == code


def test_a_plan_converts_with_its_timing() -> None:
    from std_msgs.msg import Header

    motion = MotionSegment(("a", "b"), np.array([[0.0, 0.0], [1.0, 0.5]]), np.array([0.0, 1.25]))
    touch = AllowedContacts(allow=(("x", "finger"),), end=(("x", "t"),))
    plan = TaskMotionPlan(
        steps=(PlanStep("PICK-UP x t 0 -1", (motion, Reparent("x", "hand"), touch)),),
        start=StartConfiguration(("a", "b", "c"), np.array([0.0, 0.0, 2.0])),
    )
    msg = convert.plan_msg(plan, Header(frame_id="world"), "d", 7)
    assert msg.variables == ["a", "b", "c"] and list(msg.start) == [0.0, 0.0, 2.0]
    assert msg.domain == "d" and msg.scene_revision == 7
    step = msg.steps[0]
    assert step.action == "PICK-UP x t 0 -1" and [s.kind for s in step.segments] == [0, 1, 2]
    points = step.segments[0].trajectory.points
    assert step.segments[0].trajectory.joint_names == ["a", "b"]
    assert list(points[1].positions) == [1.0, 0.5] and list(points[1].velocities) == [0.0, 0.0]
    assert (points[1].time_from_start.sec, points[1].time_from_start.nanosec) == (1, 250_000_000)
    assert step.segments[1].frame == "x" and step.segments[1].new_parent == "hand"
    contacts = step.segments[2]
    assert [(c.frame_a, c.frame_b) for c in contacts.allow_contacts] == [("finger", "x")]
    assert [(c.frame_a, c.frame_b) for c in contacts.end_contacts] == [("t", "x")]


def test_statistics_feedback_and_codes() -> None:
    stats = TmpStatistics(task_time=1.0, motion_time=2.0, task_plans=3, cache_hits=4, peak_memory=5)
    msg = convert.statistics_msg(stats, 9.0)
    assert (msg.total_time, msg.task_time, msg.motion_time) == (9.0, 1.0, 2.0)
    assert (msg.task_plans, msg.cache_hits, msg.peak_memory) == (3, 4, 5)
    feedback = convert.feedback_msg(Progress(Phase.MOTION, 4, 2, 7, 1, action="STACK a b"), 1.5)
    assert (feedback.phase, feedback.phase_name, feedback.horizon) == (2, "motion", 4)
    assert (feedback.operators_refined, feedback.operators_failed) == (7, 1)
    assert feedback.current_action == "STACK a b" and feedback.elapsed == 1.5
    assert convert.feedback_msg(None, 0.1, queued=True).phase_name == "queued"
    assert set(convert.OUTCOME_CODES) == set(Outcome)
    assert convert.OUTCOME_CODES[Outcome.SUCCESS] == 0
    assert len(set(convert.OUTCOME_CODES.values())) == len(Outcome)
