"""Compiling a plan against the controller, the scene and the measured state: every
rejection carries its code and names the step, segment and joint; grasps, releases
and their approaches are recognised, with the plan's expectations of the object."""

from __future__ import annotations

import numpy as np
import pytest
from support.control_scenes import (
    ARM_HOME,
    ARM_JOINTS,
    FINGER,
    arm_graph,
    grasp_configuration,
    with_block_at,
)

from tmkit.control.codes import ResultCode
from tmkit.control.errors import GoalRejectedError
from tmkit.control.grippers import Gripper, GripperSet
from tmkit.control.joints import JointSet
from tmkit.control.plan_input import PlanSpec, ReparentSpec, StepSpec, plan_from_model
from tmkit.control.program import ApproachKind, MotionItem, ReparentItem, ReparentKind, compile_plan
from tmkit.control.trajectory import trajectory_spec
from tmkit.plan.text import parse_plan
from tmkit.scene.kinematics import KinematicModel


def setup():
    graph = arm_graph()
    q_grasp = np.r_[grasp_configuration(), 0.02]
    T_block = KinematicModel(graph).T_world("ee", q_grasp)
    graph = with_block_at(graph, T_block)
    joints = JointSet.from_graph(graph, acceleration=6.0)
    grippers = GripperSet([Gripper("ee", FINGER, 0.02, 0.0)], graph)
    measured = np.r_[ARM_HOME, 0.02]
    return graph, joints, grippers, measured, T_block


def pick_and_place(start=ARM_HOME, grasp=None, place=None) -> PlanSpec:
    grasp = grasp_configuration() if grasp is None else grasp
    place = grasp + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]) if place is None else place
    return PlanSpec(
        variables=(*ARM_JOINTS, FINGER),
        start=np.r_[start, 0.02],
        steps=(
            StepSpec(
                "PICK-UP block",
                (trajectory_spec(ARM_JOINTS, [start, grasp]), ReparentSpec("block", "ee")),
            ),
            StepSpec(
                "PUT-DOWN block",
                (trajectory_spec(ARM_JOINTS, [grasp, place]), ReparentSpec("block", "table")),
            ),
        ),
    )


def test_grasp_release_and_their_approaches() -> None:
    graph, joints, grippers, measured, T_block = setup()
    program = compile_plan(pick_and_place(), joints, graph, grippers, measured)
    kinds = [type(item).__name__ for item in program.items]
    assert kinds == ["MotionItem", "ReparentItem", "MotionItem", "ReparentItem"]
    approach, grasp, carry, release = program.items
    assert isinstance(approach, MotionItem) and approach.approach is not None
    assert approach.approach.kind is ApproachKind.GRASP and approach.approach.frame == "block"
    np.testing.assert_allclose(approach.approach.T_world_object, T_block, atol=1e-12)
    assert isinstance(grasp, ReparentItem) and grasp.kind is ReparentKind.GRASP
    np.testing.assert_allclose(grasp.T_ee_object, np.eye(4), atol=1e-9)  # held at the grasp frame
    assert grasp.finger_motion is not None and grasp.finger_motion.end[0] == 0.0
    assert isinstance(carry, MotionItem) and carry.approach.kind is ApproachKind.PLACE
    assert isinstance(release, ReparentItem) and release.kind is ReparentKind.RELEASE
    assert release.finger_motion.start[0] == 0.0 and release.finger_motion.end[0] == 0.02
    # The release lands the block where the carry ends: the plan's placement.
    T_place = KinematicModel(graph).T_world("ee", np.r_[carry.motion.end, 0.0])
    np.testing.assert_allclose(release.T_world_object, T_place, atol=1e-9)
    assert program.step_count == 2 and program.actions == ("PICK-UP block", "PUT-DOWN block")


def test_rejections_name_what_is_wrong() -> None:
    graph, joints, grippers, measured, _ = setup()
    far = measured.copy()
    far[3] += 0.2
    with pytest.raises(GoalRejectedError, match="not at the plan's start: joint j3") as caught:
        compile_plan(pick_and_place(), joints, graph, grippers, far)
    assert caught.value.code is ResultCode.START_TOLERANCE_VIOLATED
    jump = pick_and_place()
    steps = list(jump.steps)
    steps[1] = StepSpec(
        "PUT-DOWN block", (trajectory_spec(ARM_JOINTS, [ARM_HOME, ARM_HOME + 0.1]),)
    )
    with pytest.raises(
        GoalRejectedError, match=r"step 1 \(PUT-DOWN block\), segment 0 starts with joint"
    ):
        compile_plan(
            PlanSpec(jump.variables, jump.start, tuple(steps)), joints, graph, grippers, measured
        )
    unknown = PlanSpec(("elbow",), np.zeros(1), ())
    with pytest.raises(GoalRejectedError) as caught:
        compile_plan(unknown, joints, graph, grippers, measured)
    assert caught.value.code is ResultCode.INVALID_JOINTS
    bad_frame = PlanSpec((), np.zeros(0), (StepSpec("X", (ReparentSpec("blok", "ee"),)),))
    with pytest.raises(
        GoalRejectedError, match=r"step 0 \(X\), segment 0: reparent of unknown frame 'blok'"
    ):
        compile_plan(bad_frame, joints, graph, grippers, measured)
    moving = PlanSpec((), np.zeros(0), (StepSpec("X", (ReparentSpec("j3", "table"),)),))
    with pytest.raises(GoalRejectedError, match="step 0"):
        compile_plan(moving, joints, graph, grippers, measured)


def test_a_plan_file_compiles() -> None:
    graph, joints, grippers, measured, _ = setup()
    values = " ".join(str(v) for v in measured)
    grasp = " ".join(str(v) for v in grasp_configuration())
    home = " ".join(str(v) for v in ARM_HOME)
    text = (
        f"m {' '.join(ARM_JOINTS)} {FINGER}\np {values}\n"
        f"a PICK-UP block\nm {' '.join(ARM_JOINTS)}\np {home}\np {grasp}\n"
        "r block ee\n"
    )
    program = compile_plan(plan_from_model(parse_plan(text)), joints, graph, grippers, measured)
    assert [type(i).__name__ for i in program.items] == ["MotionItem", "ReparentItem"]
    assert program.items[0].approach is not None
