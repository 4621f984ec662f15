"""The control law of one tick: commands respect the position, velocity and
acceleration limits whatever the reference asks; a static reference is reached; a
stop decelerates at the acceleration limit; the workspace task moves the end effector
onto its corrected target; and a tick allocates nothing, even with wide vectors."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from support.control_scenes import ARM_HOME, ARM_JOINTS, arm_graph

from tmkit.control.joints import JointSet
from tmkit.control.segment import WorkspaceTask
from tmkit.control.tracker import TickInput, Tracker
from tmkit.scene.kinematics import KinematicModel
from tmkit.scene.transforms import from_translation_rpy

DT = 0.001


def make(extra: int = 0) -> tuple[Tracker, JointSet]:
    graph = arm_graph(extra=extra)
    joints = JointSet.from_graph(graph, acceleration=6.0)
    return Tracker(joints, graph, ["ee"]), joints


def test_limits_hold_for_any_reference() -> None:
    tracker, joints = make()
    rng = np.random.default_rng(0)
    q0 = np.clip(np.r_[ARM_HOME, 0.01], joints.lower, joints.upper)
    tracker.reset(q0)
    inp = TickInput(len(joints))
    previous_q, previous_v = q0.copy(), np.zeros(len(joints))
    for tick in range(3000):
        if tick % 100 == 0:  # jump anywhere, including far outside the limits
            inp.q_ref[:] = rng.uniform(joints.lower - 1.0, joints.upper + 1.0)
        command = tracker.step(inp, DT)
        q, v = command.positions, command.velocities
        assert np.all(q >= joints.lower - 1e-12) and np.all(q <= joints.upper + 1e-12)
        assert np.all(np.abs(v) <= joints.velocity + 1e-9)
        assert np.all(np.abs(v - previous_v) <= joints.acceleration * DT + 1e-9)
        np.testing.assert_allclose(q - previous_q, v * DT, atol=1e-12)
        previous_q, previous_v = q.copy(), v.copy()


def test_reaches_a_static_reference_and_stops_at_the_acceleration_limit() -> None:
    tracker, joints = make()
    tracker.reset(np.r_[ARM_HOME, 0.0])
    inp = TickInput(len(joints))
    inp.q_ref[:] = np.r_[ARM_HOME + 0.3, 0.015]
    for _ in range(2000):
        command = tracker.step(inp, DT)
    np.testing.assert_allclose(command.positions, inp.q_ref, atol=1e-6)
    # Move, then stop: the speed falls by at most a·dt per tick, to rest.
    inp.q_ref[:7] = ARM_HOME - 1.0
    for _ in range(300):
        tracker.step(inp, DT)
    inp.stop = True
    speeds = []
    for _ in range(1000):
        speeds.append(np.abs(tracker.step(inp, DT).velocities[:7]).max())
    assert speeds[0] > 0.5
    assert np.all(np.diff(speeds) <= 1e-12) and speeds[-1] < 1e-9
    assert np.all(-np.diff(speeds) <= joints.acceleration[0] * DT + 1e-9)


def test_workspace_task_moves_the_hand_onto_the_corrected_target() -> None:
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration=6.0)
    tracker = Tracker(joints, graph, ["ee"])
    model = KinematicModel(graph)
    q0 = np.r_[ARM_HOME, 0.02]
    tracker.reset(q0)
    inp = TickInput(len(joints))
    inp.q_ref[:] = q0
    C = from_translation_rpy((0.0, 0.02, -0.01), (0.0, 0.0, 0.05))  # 2 cm, 1 cm, 0.05 rad
    inp.task, inp.free_offset, inp.blend, inp.arm = WorkspaceTask(0, C_left=C), True, 1.0, 0
    for _ in range(1500):
        command = tracker.step(inp, DT)
    T_plan = model.T_world("ee", q0)
    T = model.T_world("ee", command.positions)
    np.testing.assert_allclose(T, C @ T_plan, atol=2e-5)
    assert command.workspace_error_norm < 1e-5
    assert command.positions[7] == pytest.approx(0.02)  # the finger is no arm joint: it holds


def test_workspace_error_follows_a_moving_reference() -> None:
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration=6.0)
    tracker = Tracker(joints, graph, ["ee"])
    model = KinematicModel(graph)
    q0 = np.r_[ARM_HOME, 0.02]
    tracker.reset(q0)
    inp = TickInput(len(joints))
    C = from_translation_rpy((0.02, 0.0, 0.0))
    inp.task, inp.free_offset, inp.blend = WorkspaceTask(0, C_left=C), True, 1.0
    errors = []
    for tick in range(2000):
        t = (tick + 1) * DT
        inp.q_ref[:7] = ARM_HOME + 0.2 * np.sin(2.0 * t)  # the plan keeps moving
        inp.v_ref[:7] = 0.4 * np.cos(2.0 * t)
        inp.q_ref[7] = 0.02
        command = tracker.step(inp, DT)
        errors.append(command.workspace_error_norm)
    assert max(errors[500:]) < 1e-3  # the feedforward keeps the correction while moving
    T = model.T_world("ee", command.positions)
    T_plan = model.T_world("ee", inp.q_ref)
    np.testing.assert_allclose(T[:3, 3] - T_plan[:3, 3], [0.02, 0.0, 0.0], atol=1e-3)


def test_step_allocates_nothing_with_wide_vectors() -> None:
    tracker, joints = make(extra=2000)
    n = len(joints)
    q0 = np.zeros(n)
    q0[:7] = ARM_HOME
    tracker.reset(q0)
    inp = TickInput(n)
    inp.q_ref[:] = q0
    inp.task = WorkspaceTask(0, C_left=from_translation_rpy((0.0, 0.01, 0.0)))
    inp.free_offset, inp.blend = True, 0.5

    def run(ticks: int) -> None:
        for tick in range(ticks):
            inp.q_ref[7:] = 0.001 * tick
            inp.stop = tick % 100 > 90  # through every branch: tracking, stopping
            tracker.step(inp, DT)

    run(200)  # numpy's first-call caches
    tracemalloc.start()
    start = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    run(300)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert current - start < 2048
    assert peak - start < 8192 < q0.nbytes  # no temporary of the joint vector's size
    assert list(joints.names[:7]) == list(ARM_JOINTS)
