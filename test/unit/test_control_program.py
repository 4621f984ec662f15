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
from tmkit.control.program import (
    ApproachKind,
    ContactsItem,
    MotionItem,
    ReparentItem,
    ReparentKind,
    compile_plan,
)
from tmkit.control.trajectory import trajectory_spec
from tmkit.plan.model import AllowedContacts
from tmkit.plan.text import parse_plan
from tmkit.scene.kinematics import KinematicModel
from tmkit.scene.transforms import inverse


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
    ghost = PlanSpec((), np.zeros(0), (StepSpec("X", (AllowedContacts((("ee", "ghost"),)),)),))
    with pytest.raises(
        GoalRejectedError, match=r"step 0 \(X\), segment 0: a contact of unknown frame 'ghost'"
    ):
        compile_plan(ghost, joints, graph, grippers, measured)


def test_changes_of_contacts_are_items_that_leave_the_approaches_alone() -> None:
    graph, joints, grippers, measured, _ = setup()
    plain = pick_and_place()
    touch = AllowedContacts(allow=(("block", "ee"),))
    pick, place = plain.steps
    steps = (
        StepSpec(pick.action, (pick.segments[0], touch, pick.segments[1])),
        StepSpec(place.action, (*place.segments, AllowedContacts(end=(("block", "ee"),)))),
    )
    program = compile_plan(
        PlanSpec(plain.variables, plain.start, steps), joints, graph, grippers, measured
    )
    kinds = [type(item).__name__ for item in program.items]
    assert kinds == [
        "MotionItem",
        "ContactsItem",
        "ReparentItem",
        "MotionItem",
        "ReparentItem",
        "ContactsItem",
    ]
    before = compile_plan(plain, joints, graph, grippers, measured)
    approach = program.items[0]
    assert isinstance(approach, MotionItem) and approach.approach is not None
    assert approach.approach.kind is before.items[0].approach.kind  # type: ignore[union-attr]
    assert program.items[1] == ContactsItem(0, 1, pick.action, touch)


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


def test_a_hand_closed_before_its_first_grasp_is_opened_first() -> None:
    """As after a stop between closing on an object and the scene's reparent."""
    graph, joints, grippers, _, _ = setup()
    closed = np.r_[ARM_HOME, 0.0]
    plain = pick_and_place()
    plan = PlanSpec(plain.variables, closed, plain.steps)
    program = compile_plan(plan, joints, graph, grippers, closed)
    opening, approach, grasp, *_ = program.items
    assert isinstance(opening, MotionItem) and opening.approach is None
    assert opening.motion.start[0] == 0.0 and opening.motion.end[0] == 0.02
    assert isinstance(approach, MotionItem) and approach.approach is not None
    assert isinstance(grasp, ReparentItem) and grasp.finger_motion is not None
    assert grasp.finger_motion.start[0] == 0.02  # closes from open again
    # open already: nothing added
    assert len(compile_plan(pick_and_place(), joints, graph, grippers, plain.start).items) == 4


def test_a_plan_that_starts_holding_an_object_releases_it_with_the_hand() -> None:
    """A plan made while the robot held the block (after a stop): its first reparent is
    a release by the gripper that holds it, so the fingers open and the carry is a place
    approach; the hand is not opened before it."""
    graph, joints, grippers, _, _ = setup()
    grasp = grasp_configuration()
    q = graph.variables.configuration(np.r_[grasp, 0.0])
    held = graph.reparent("block", "ee", q)
    start = np.r_[grasp, 0.0]
    place = grasp + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    plan = PlanSpec(
        (*ARM_JOINTS, FINGER),
        start,
        (
            StepSpec(
                "PUT-DOWN block",
                (trajectory_spec(ARM_JOINTS, [grasp, place]), ReparentSpec("block", "table")),
            ),
        ),
    )
    carry, release = compile_plan(plan, joints, held, grippers, start).items
    assert isinstance(carry, MotionItem) and carry.approach is not None
    assert carry.approach.kind is ApproachKind.PLACE
    assert isinstance(release, ReparentItem) and release.kind is ReparentKind.RELEASE
    assert release.gripper == 0 and release.finger_motion is not None
    assert release.finger_motion.end[0] == 0.02
    T_ee_block = inverse(held.T_world("ee", q)) @ held.T_world("block", q)
    np.testing.assert_allclose(carry.approach.T_ee_object, T_ee_block, atol=1e-12)
