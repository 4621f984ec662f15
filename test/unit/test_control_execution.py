"""Executing a plan with a grasp, closed loop in process: the controller ticks at
1 kHz against a servo plant, the block behaves as a real one (held only when the
closing hand is at it), and the state machine runs at 100 Hz. With the workspace
correction the grasp of a block 2 cm from where the plan assumed it succeeds and the
block lands where the plan puts it; without it the grasp misses (GRASP_FAILED).
Cancels, refused reparents and a gripper closing on nothing end as they should; the
plan's changes of the allowed contacts are passed on to the scene in order, without
separating an approach from its grasp."""

from __future__ import annotations

import numpy as np
from support.control_scenes import (
    ARM_HOME,
    ARM_JOINTS,
    FINGER,
    BlockWorld,
    ServoPlant,
    arm_graph,
    grasp_configuration,
    with_block_at,
)

from tmkit.control.codes import ResultCode
from tmkit.control.controller import Controller
from tmkit.control.execution import (
    CallContacts,
    CallReparent,
    ExecutionSettings,
    Finish,
    PlanExecution,
    RunSegment,
    StopMotion,
)
from tmkit.control.grippers import Gripper, GripperSet
from tmkit.control.joints import JointSet
from tmkit.control.plan_input import PlanSpec, ReparentSpec, StepSpec
from tmkit.control.program import compile_plan
from tmkit.control.tracker import Tracker
from tmkit.control.trajectory import trajectory_spec
from tmkit.plan.model import AllowedContacts
from tmkit.scene.kinematics import KinematicModel
from tmkit.scene.transforms import from_translation_rpy

DT = 0.001
GRASP = grasp_configuration()
PLACE = GRASP + np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
TOUCH = AllowedContacts(allow=(("block", "ee"),))
UNTOUCH = AllowedContacts(end=(("block", "ee"),))


class Run:
    def __init__(
        self,
        offset=(0.0, 0.02, 0.0),
        measured_objects=True,
        reparent_ok=True,
        correct=True,
        contacts=False,
        contacts_answer: bool | None = True,
    ) -> None:
        graph = arm_graph()
        self.model = KinematicModel(graph)
        q_grasp = np.r_[GRASP, 0.02]
        self.T_planned = self.model.T_world("ee", q_grasp)
        self.graph = with_block_at(graph, self.T_planned)
        self.joints = JointSet.from_graph(self.graph, acceleration=6.0)
        self.grippers = GripperSet([Gripper("ee", FINGER, 0.02, 0.0, speed=0.05)], self.graph)
        self.controller = Controller(Tracker(self.joints, self.graph, ["ee"]))
        self.plant = ServoPlant(np.r_[ARM_HOME, 0.02])
        self.controller.initialize(self.plant.q)
        self.world = BlockWorld(self.graph, from_translation_rpy(offset) @ self.T_planned)
        self.measured_objects, self.reparent_ok = measured_objects, reparent_ok
        self.contacts_answer = contacts_answer
        touch, untouch = ((TOUCH,), (UNTOUCH,)) if contacts else ((), ())
        plan = PlanSpec(
            (*ARM_JOINTS, FINGER),
            np.r_[ARM_HOME, 0.02],
            (
                StepSpec(
                    "PICK-UP block",
                    (
                        trajectory_spec(ARM_JOINTS, [ARM_HOME, GRASP]),
                        *touch,
                        ReparentSpec("block", "ee"),
                    ),
                ),
                StepSpec(
                    "PUT-DOWN block",
                    (
                        trajectory_spec(ARM_JOINTS, [GRASP, PLACE]),
                        ReparentSpec("block", "table"),
                        *untouch,
                    ),
                ),
            ),
        )
        program = compile_plan(plan, self.joints, self.graph, self.grippers, self.plant.q)
        self.machine = PlanExecution(
            program, self.joints, ["ee"], ExecutionSettings(correct=correct)
        )
        self.reparents: list[tuple[str, str]] = []
        self.scene_calls: list[object] = []  # reparents and changes of contacts, in order
        self.t = 0.0

    # Sensing, as the node answers it
    def finger(self, gripper: int) -> tuple[float, float]:
        k = self.joints.index_of(FINGER)
        return float(self.plant.q[k]), float(self.plant.v[k])

    def end_effector_pose(self, gripper: int) -> np.ndarray:
        return self.model.T_world("ee", self.plant.q)

    def object_pose(self, frame: str) -> np.ndarray | None:
        return self.world.T_world_block.copy() if self.measured_objects else None

    def perform(self, directives) -> Finish | None:
        for d in directives:
            if isinstance(d, RunSegment):
                self.controller.submit(d.segment)
            elif isinstance(d, StopMotion):
                self.controller.request_stop()
            elif isinstance(d, CallContacts):
                self.scene_calls.append(d.change)
                if self.contacts_answer is not None:
                    ok = self.contacts_answer
                    self.machine.reparent_answered(ok, "" if ok else "unknown frame 'block'")
            elif isinstance(d, CallReparent):
                self.reparents.append((d.frame, d.new_parent))
                self.scene_calls.append((d.frame, d.new_parent))
                self.machine.reparent_answered(
                    self.reparent_ok, "" if self.reparent_ok else "stale revision"
                )
            elif isinstance(d, Finish):
                return d
        return None

    def run(self, seconds: float = 30.0, cancel_at: float | None = None) -> Finish:
        finger = self.joints.index_of(FINGER)
        for tick in range(round(seconds / DT)):
            command = self.controller.tick(self.t, DT, self.plant.q, 0.001)
            self.plant.step(command.positions, command.velocities)
            self.world.update(self.plant, float(command.positions[finger]))
            self.t += DT
            if tick % 10 == 0:
                directives = []
                if cancel_at is not None and self.t >= cancel_at:
                    directives += self.machine.cancel()
                    cancel_at = None
                directives += self.machine.advance(self.t, self.controller.status, self)
                finished = self.perform(directives)
                if finished is not None:
                    return finished
        raise AssertionError(f"the run did not finish in {seconds} s: {self.machine.progress()}")


def test_grasp_of_a_displaced_block_succeeds_with_the_correction() -> None:
    run = Run(offset=(0.0, 0.02, 0.0))
    result = run.run()
    assert result.code is ResultCode.SUCCESSFUL, result.message
    assert run.reparents == [("block", "ee"), ("block", "table")]
    assert run.machine.progress().steps_completed == 2
    assert run.machine.progress().max_workspace_error >= 0.019  # it saw the 2 cm
    # The block lands where the plan puts it (the correction decays after the grasp).
    T_place = run.model.T_world("ee", np.r_[PLACE, 0.0])
    ((frame, error),) = run.machine.placements
    assert frame == "block" and error < 0.003
    np.testing.assert_allclose(run.world.T_world_block[:3, 3], T_place[:3, 3], atol=0.003)


def test_the_same_grasp_misses_without_the_correction() -> None:
    run = Run(offset=(0.0, 0.02, 0.0), correct=False)
    result = run.run()
    assert result.code is ResultCode.GRASP_FAILED
    assert (
        "the grasp of block missed: it is 2.0 cm from where the ee gripper should hold it"
        in result.message
    )


def test_a_block_where_the_plan_assumed_it_needs_no_correction() -> None:
    run = Run(offset=(0.0, 0.0, 0.0), correct=False)
    assert run.run().code is ResultCode.SUCCESSFUL


def test_a_block_too_far_off_is_not_grasped() -> None:
    run = Run(offset=(0.06, 0.0, 0.0))
    result = run.run()
    assert result.code is ResultCode.GRASP_FAILED
    assert "6.0 cm from where the plan assumed it" in result.message


def test_cancel_stops_and_holds() -> None:
    run = Run()
    result = run.run(cancel_at=0.5)
    assert result.code is ResultCode.CANCELED
    assert np.abs(run.controller.tracker.command.velocities).max() < 1e-3
    assert run.reparents == []


def test_a_refused_reparent_ends_the_run() -> None:
    run = Run(reparent_ok=False)
    result = run.run()
    assert result.code is ResultCode.REPARENT_REJECTED
    assert "refused to reparent block under ee: stale revision" in result.message


def test_without_object_poses_a_hand_closing_on_nothing_fails() -> None:
    run = Run(offset=(0.0, 0.02, 0.0), measured_objects=False, correct=False)
    result = run.run()
    assert result.code is ResultCode.GRASP_FAILED and "closed on nothing" in result.message


def test_without_object_poses_a_good_grasp_holds() -> None:
    run = Run(offset=(0.0, 0.0, 0.0), measured_objects=False)
    assert run.run().code is ResultCode.SUCCESSFUL


def test_changes_of_contacts_go_to_the_scene_in_order_and_keep_the_correction() -> None:
    run = Run(contacts=True)  # the block 2 cm off: only the grasp approach's task gets it
    result = run.run()
    assert result.code is ResultCode.SUCCESSFUL, result.message
    assert run.scene_calls == [TOUCH, ("block", "ee"), ("block", "table"), UNTOUCH]
    (frame, error), *_ = run.machine.placements
    assert frame == "block" and error < 0.005


def test_a_refused_change_of_contacts_ends_the_run() -> None:
    run = Run(contacts=True, contacts_answer=False)
    result = run.run()
    assert result.code is ResultCode.REPARENT_REJECTED
    assert "refused the change of the allowed contacts: unknown frame" in result.message
    assert run.reparents == []


def test_an_unanswered_change_of_contacts_times_out() -> None:
    run = Run(contacts=True, contacts_answer=None)
    result = run.run()
    assert result.code is ResultCode.REPARENT_REJECTED
    assert "did not answer the change of the allowed contacts" in result.message
