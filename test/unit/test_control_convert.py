"""Messages into the control core: a TaskMotionPlan and a JointTrajectory become specs
(untimed when every time is 0; velocities only when every point has them), bad
segments and tolerances are rejected naming the field, and tolerances follow
control_msgs' 0 → default, −1 → none."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from tmkit_control.convert import plan_of, tolerances_of, trajectory_of
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tmkit.control.errors import GoalRejectedError
from tmkit.control.plan_input import ReparentSpec
from tmkit.plan.model import AllowedContacts
from tmkit_interfaces.msg import AllowedCollision, PlanSegment, PlanStep, TaskMotionPlan


def trajectory(times, positions, velocities=None) -> JointTrajectory:
    msg = JointTrajectory(joint_names=["a", "b"])
    for i, (t, p) in enumerate(zip(times, positions, strict=True)):
        point = JointTrajectoryPoint(
            positions=p, time_from_start=Duration(sec=int(t), nanosec=int((t % 1) * 1e9))
        )
        if velocities is not None and velocities[i] is not None:
            point.velocities = velocities[i]
        msg.points.append(point)
    return msg


def test_trajectories() -> None:
    timed = trajectory_of(trajectory([0.5, 1.0], [[0.0, 1.0], [1.0, 2.0]], [[0, 0], [1, 1]]), "t")
    np.testing.assert_allclose(timed.times, [0.5, 1.0])
    assert timed.velocities is not None and timed.accelerations is None
    untimed = trajectory_of(trajectory([0, 0], [[0.0, 1.0], [1.0, 2.0]]), "t")
    assert untimed.times is None
    with pytest.raises(GoalRejectedError, match="point 1 has 0 velocities for 2 joints"):
        trajectory_of(trajectory([0.5, 1.0], [[0, 1], [1, 2]], [[0, 0], None]), "t")


def test_plans() -> None:
    msg = TaskMotionPlan(variables=["a", "b"], start=[0.0, 1.0])
    motion = PlanSegment(
        kind=PlanSegment.MOTION, trajectory=trajectory([0, 0], [[0.0, 1.0], [1.0, 2.0]])
    )
    grasp = PlanSegment(kind=PlanSegment.REPARENT, frame="block", new_parent="hand")
    msg.steps = [PlanStep(action="PICK-UP block", segments=[motion, grasp])]
    plan = plan_of(msg)
    assert plan.variables == ("a", "b") and plan.segment_count == 2
    assert plan.steps[0].segments[1] == ReparentSpec("block", "hand")
    touch = PlanSegment(
        kind=PlanSegment.CONTACTS,
        allow_contacts=[AllowedCollision(frame_a="hand", frame_b="block")],
    )
    msg.steps[0].segments.insert(1, touch)
    assert plan_of(msg).steps[0].segments[1] == AllowedContacts(allow=(("block", "hand"),))
    touch.end_contacts = [AllowedCollision(frame_a="block", frame_b="hand")]
    with pytest.raises(GoalRejectedError, match=r"segment 1: .* both allowed and ended"):
        plan_of(msg)
    del msg.steps[0].segments[1]
    msg.steps[0].segments[1].kind = 7
    with pytest.raises(
        GoalRejectedError, match=r"step 0 \(PICK-UP block\), segment 1: unknown segment kind 7"
    ):
        plan_of(msg)


def test_tolerances() -> None:
    from control_msgs.msg import JointTolerance

    entries = [JointTolerance(name="b", position=-1.0), JointTolerance(name="c", position=0.0)]
    with pytest.raises(GoalRejectedError, match="names joint 'c', which is not in the trajectory"):
        tolerances_of(["a", "b"], entries, 0.1, "path_tolerance")
    values = tolerances_of(
        ["a", "b"], [*entries[:1], JointTolerance(name="a", position=0.2)], 0.1, "p"
    )
    assert values[0] == 0.2 and math.isinf(values[1])
    np.testing.assert_array_equal(tolerances_of(["a"], [], 0.1, "p"), [0.1])
