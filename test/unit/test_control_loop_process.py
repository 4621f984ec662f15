"""The control loop in its own process, closed through shared memory with a servo plant
in this process, on sim time (each joint state one tick): it holds, follows a segment
to success, stops on request, and reports its ticks in the timing ring."""

from __future__ import annotations

import numpy as np
import pytest
from support.control_scenes import ARM_HOME, ARM_JOINTS, ServoPlant, arm_graph
from tmkit_control.loop_client import CommandView, LoopClient
from tmkit_control.loop_process import LoopConfig

from tmkit.control.controller import ControllerSettings, SegmentState
from tmkit.control.joints import JointSet
from tmkit.control.motion import Interpolation, build_motion
from tmkit.control.segment import Segment
from tmkit.control.tracker import TrackerSettings
from tmkit.control.trajectory import trajectory_spec

DT = 0.001


@pytest.fixture
def rig():
    graph = arm_graph()
    joints = JointSet.from_graph(graph, acceleration=6.0)
    client = LoopClient(
        LoopConfig.of(
            graph,
            joints=joints,
            end_effectors=("ee",),
            tracker=TrackerSettings(),
            controller=ControllerSettings(),
            period=DT,
            sim_time=True,
            busy_wait=0.0,
            priority=0,
            ring=4096,
        )
    )
    assert client.wait_running(60.0), client.failure
    yield client, joints
    client.close()


def run(client: LoopClient, plant: ServoPlant, steps: int, t0: float) -> float:
    p, v = np.zeros(len(plant.q)), np.zeros(len(plant.q))
    t = t0
    for i in range(steps):
        t += DT
        client.write_state(plant.q, plant.v, t, 0.0, True, i)
        assert client.wait_command(5.0), client.failure
        assert client.read_command(p, v) > 0
        plant.step(p, v)
    return t


def test_holds_follows_and_stops(rig) -> None:
    client, joints = rig
    q0 = np.zeros(len(joints))
    q0[:7] = ARM_HOME
    plant = ServoPlant(q0)
    t = run(client, plant, 50, 0.0)
    assert client.initialized
    np.testing.assert_allclose(plant.q, q0, atol=1e-9)  # holding
    status = client.status()
    spec = trajectory_spec(ARM_JOINTS, [status.reference[:7], ARM_HOME + 0.3])
    motion = build_motion(spec, joints, interpolation=Interpolation.QUINTIC)
    client.submit(Segment(motion, np.array([0.05]), np.array([0.005]), 1.0, tag=5))
    t = run(client, plant, round((motion.duration + 0.3) / DT), t)
    command = CommandView(len(joints))
    status = client.status(command)
    assert status.tag == 5 and status.state is SegmentState.SUCCEEDED, status.code
    np.testing.assert_allclose(plant.q[:7], ARM_HOME + 0.3, atol=0.005)
    np.testing.assert_allclose(command.positions[:7], ARM_HOME + 0.3, atol=1e-6)
    # A stop: at rest within the acceleration limit, then holding.
    spec = trajectory_spec(ARM_JOINTS, [ARM_HOME + 0.3, ARM_HOME - 0.5])
    client.submit(
        Segment(
            build_motion(spec, joints, interpolation=Interpolation.QUINTIC),
            np.array([1.0]),
            np.array([0.01]),
            1.0,
            tag=6,
        )
    )
    t = run(client, plant, 400, t)
    client.request_stop()
    t = run(client, plant, 600, t)
    status = client.status(command)
    assert status.state is SegmentState.CANCELED and not status.stopping
    assert np.abs(command.velocities).max() < 1e-9
    summary = client.statistics()
    assert summary.cycles >= 1500 and summary.qp_p50 > 0.0
