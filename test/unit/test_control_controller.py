"""The loop's tick: it follows a segment within tolerance and reports success, fails and
holds on a path or goal violation or a lost joint state (pausing first while it is only
late), stops on a cancel within the acceleration limits, holds with no goal, and
allocates nothing per tick with a segment running on wide vectors."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from support.control_scenes import ARM_HOME, ARM_JOINTS, ServoPlant, arm_graph

from tmkit.control.codes import ResultCode
from tmkit.control.controller import (
    CLOCK_WENT_BACK,
    Controller,
    ControllerSettings,
    SegmentState,
)
from tmkit.control.errors import ControlError
from tmkit.control.joints import JointSet
from tmkit.control.motion import Interpolation, build_motion
from tmkit.control.segment import Segment
from tmkit.control.tracker import Tracker
from tmkit.control.trajectory import trajectory_spec

DT = 0.001


class Rig:
    """A controller on the test arm closing the loop through a servo plant."""

    def __init__(self, extra: int = 0) -> None:
        graph = arm_graph(extra=extra)
        self.joints = JointSet.from_graph(graph, acceleration=6.0)
        self.controller = Controller(Tracker(self.joints, graph, ["ee"]), ControllerSettings())
        q0 = np.zeros(len(self.joints))
        q0[:7] = ARM_HOME
        self.plant = ServoPlant(q0)
        self.controller.initialize(self.plant.q)
        self.t = 0.0

    def segment(self, goal, path=0.05, final=0.005, goal_time=0.5, tag=1) -> Segment:
        start = self.controller.status.reference[:7].copy()
        spec = trajectory_spec(ARM_JOINTS, [start, np.asarray(goal)])
        motion = build_motion(spec, self.joints, interpolation=Interpolation.QUINTIC)
        return Segment(motion, np.array([path]), np.array([final]), goal_time, tag=tag)

    def run(self, seconds: float, age: float = 0.001, disturb=None) -> list[np.ndarray]:
        commands = []
        for _ in range(round(seconds / DT)):
            command = self.controller.tick(self.t, DT, self.plant.q, age)
            commands.append(command.positions.copy())
            q_command = command.positions if disturb is None else disturb(command.positions)
            self.plant.step(q_command, command.velocities)
            self.t += DT
        return commands


def test_follows_a_segment_and_succeeds() -> None:
    rig = Rig()
    goal = ARM_HOME + np.array([0.4, -0.3, 0.2, 0.5, -0.2, 0.3, 0.1])
    rig.controller.submit(rig.segment(goal, tag=7))
    rig.run(0.01)
    status = rig.controller.status
    assert status.tag == 7 and status.state is SegmentState.RUNNING
    rig.run(rig.controller._segment.motion.duration + 0.3)
    assert status.state is SegmentState.SUCCEEDED and status.code is ResultCode.SUCCESSFUL
    assert 0.0 < status.max_tracking_error < 0.01
    np.testing.assert_allclose(rig.plant.q[:7], goal, atol=0.005)
    rig.run(0.5)  # holds the end
    np.testing.assert_allclose(rig.plant.q[:7], goal, atol=1e-4)


def test_path_violation_stops_and_holds() -> None:
    rig = Rig()
    rig.controller.submit(rig.segment(ARM_HOME + 0.6, path=0.02, tag=3))
    rig.run(0.2)

    def stuck_joint(q: np.ndarray) -> np.ndarray:  # j2 does not follow its command
        out = q.copy()
        out[2] = ARM_HOME[2]
        return out

    rig.run(1.0, disturb=stuck_joint)
    status = rig.controller.status
    assert status.state is SegmentState.FAILED
    assert status.code is ResultCode.PATH_TOLERANCE_VIOLATED
    assert rig.joints.names[status.failed_joint] == "j2" and status.failed_error > 0.02
    assert not status.stopping  # at rest again
    held = rig.run(0.3)
    assert np.abs(held[-1] - held[0]).max() < 1e-12  # holding still


def test_goal_violation_after_the_goal_time() -> None:
    rig = Rig()
    rig.controller.submit(rig.segment(ARM_HOME + 0.2, path=1.0, final=0.001, goal_time=0.2))

    def offset_joint(q: np.ndarray) -> np.ndarray:  # j0 settles 5 mrad short
        out = q.copy()
        out[0] -= 0.005
        return out

    rig.run(2.0, disturb=offset_joint)
    assert rig.controller.status.code is ResultCode.GOAL_TOLERANCE_VIOLATED


def test_stale_joint_states_pause_and_resume_the_segment() -> None:
    rig = Rig()
    goal = ARM_HOME + 0.5
    rig.controller.submit(rig.segment(goal))
    rig.run(0.3)
    status = rig.controller.status
    progress = status.progress
    paused = np.array(rig.run(0.4, age=0.025))  # the state stopped updating 25 ms ago
    assert status.fault and not status.lost and status.fault_age == pytest.approx(0.025)
    assert status.state is SegmentState.RUNNING  # paused, not failed
    v = np.diff(paused, axis=0) / DT
    assert np.abs(v[-20:]).max() < 1e-9  # slowed to a stop within pause_time (0.2 s)
    assert np.abs(np.diff(v, axis=0) / DT).max() <= 6.0 * (1 + 1e-6)
    assert status.progress < 0.9
    assert status.progress > progress
    rig.run(rig.controller._segment.motion.duration + 0.5)  # fresh states: it resumes
    assert not status.fault
    assert status.state is SegmentState.SUCCEEDED and status.code is ResultCode.SUCCESSFUL
    np.testing.assert_allclose(rig.plant.q[:7], goal, atol=0.005)


def test_lost_joint_states_fail_the_segment_and_hold() -> None:
    rig = Rig()
    rig.controller.submit(rig.segment(ARM_HOME + 0.5))
    rig.run(0.3)
    rig.run(0.1, age=0.025)
    rig.run(0.3, age=1.2)  # past lost_timeout (1 s)
    status = rig.controller.status
    assert status.fault and status.lost and status.fault_age == pytest.approx(1.2)
    assert status.code is ResultCode.STATE_LOST and status.state is SegmentState.FAILED
    held = rig.run(0.2, age=1.5)
    assert np.abs(held[-1] - held[0]).max() < 1e-12
    rig.run(0.01)  # fresh states again: the fault clears, the robot still holds
    assert not status.fault and not status.lost
    assert status.state is SegmentState.FAILED


def test_a_clock_that_goes_back_fails_the_running_segment_and_holds() -> None:
    rig = Rig()
    rig.controller.clock_went_back()  # no segment: nothing to fail, it holds
    assert rig.controller.status.state is SegmentState.IDLE
    rig.controller.submit(rig.segment(ARM_HOME + 0.5))
    rig.run(0.3)
    status = rig.controller.status
    assert status.state is SegmentState.RUNNING
    rig.controller.clock_went_back()  # a restarted simulation: its time starts over
    rig.t = 0.0
    assert status.code is ResultCode.STATE_LOST and status.state is SegmentState.FAILED
    assert status.fault_age == CLOCK_WENT_BACK and not status.fault
    rig.run(1.0)  # decelerates within the limits, then holds
    held = rig.run(0.2)
    assert np.abs(held[-1] - held[0]).max() < 1e-12
    assert not status.stopping and status.state is SegmentState.FAILED


def test_settings_reject_a_lost_timeout_below_the_state_timeout() -> None:
    with pytest.raises(ControlError, match="lost_timeout"):
        ControllerSettings(state_timeout=0.05, lost_timeout=0.01)


def test_cancel_decelerates_within_the_limits() -> None:
    rig = Rig()
    rig.controller.submit(rig.segment(ARM_HOME + 1.0))
    rig.run(0.4)
    speed = np.abs(rig.controller.tracker.command.velocities).max()
    assert speed > 0.5
    rig.controller.request_stop()
    commands = np.array(rig.run(0.6))
    v = np.diff(commands, axis=0) / DT
    a = np.diff(v, axis=0) / DT
    assert np.abs(a).max() <= 6.0 * (1 + 1e-6)
    assert rig.controller.status.code is ResultCode.CANCELED
    assert np.abs(v[-50:]).max() < 1e-9  # at rest, holding


def test_holds_without_a_goal_and_rejects_ticks_before_a_state() -> None:
    rig = Rig()
    held = rig.run(0.5)
    assert rig.controller.status.state is SegmentState.IDLE
    np.testing.assert_allclose(held[-1][:7], ARM_HOME, atol=1e-12)
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration=6.0)
    fresh = Controller(Tracker(joints, graph, ["ee"]))
    with pytest.raises(ControlError, match="before its first joint state"):
        fresh.tick(0.0, DT, np.zeros(len(joints)), 0.0)


def test_tick_allocates_nothing_while_a_segment_runs() -> None:
    rig = Rig(extra=2000)
    controller = rig.controller
    names = [*ARM_JOINTS, *(f"x{i}" for i in range(2000))]
    start = controller.status.reference[:7]
    spec = trajectory_spec(
        names, [np.r_[start, np.zeros(2000)], np.r_[start + 0.5, np.full(2000, 0.5)]]
    )
    motion = build_motion(spec, rig.joints, interpolation=Interpolation.QUINTIC)
    controller.submit(Segment(motion, np.array([1.0]), np.array([0.1]), 1.0))
    q = rig.plant.q
    for i in range(100):
        controller.tick(i * DT, DT, q, 0.001)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for i in range(100, 400):
        controller.tick(i * DT, DT, q, 0.001)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert controller.status.state is SegmentState.RUNNING
    assert current - before < 2048
    assert peak - before < 8192 < q.nbytes


def test_offsets_are_free_held_or_decayed() -> None:
    from tmkit.control.segment import OffsetMode, WorkspaceTask
    from tmkit.scene.transforms import from_translation_rpy

    rig = Rig()
    controller = rig.controller
    still = ARM_HOME.copy()

    def segment(offset, task=None, seconds=0.5):
        start = controller.status.reference[:7].copy()
        spec = trajectory_spec(ARM_JOINTS, [start, still], times=[0.0, seconds])
        motion = build_motion(spec, rig.joints, interpolation=Interpolation.QUINTIC)
        return Segment(motion, np.array([1.0]), np.array([1.0]), 1.0, offset, task)

    # A task moves the command off the reference (the hand 2 cm over) ...
    task = WorkspaceTask(0, C_left=from_translation_rpy((0.0, 0.02, 0.0)), ramp=0.0)
    controller.submit(segment(OffsetMode.FREE, task))
    rig.run(1.5)
    offset = controller.tracker.command.positions[:7] - controller.status.reference[:7]
    assert np.abs(offset).max() > 0.01
    # ... a held segment keeps that offset ...
    controller.submit(segment(OffsetMode.HOLD))
    rig.run(1.0)
    held = controller.tracker.command.positions[:7] - controller.status.reference[:7]
    np.testing.assert_allclose(held, offset, atol=1e-9)
    # ... and a decaying one takes the command back onto the reference.
    controller.submit(segment(OffsetMode.DECAY))
    rig.run(1.0)
    back = controller.tracker.command.positions[:7] - controller.status.reference[:7]
    assert np.abs(back).max() < 1e-9
