"""The control loop in its own process, closed through shared memory with a servo plant
in this process, on sim time (each joint state one tick): it holds, follows a segment
to success, stops on request, and reports its ticks in the timing ring."""

from __future__ import annotations

import time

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
        client.write_state(plant.q, plant.v, t, time.monotonic(), True, i)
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


class _NoPipe:
    def poll(self) -> bool:
        return False


class _Counter:
    def __init__(self) -> None:
        self.count = 0

    def release(self) -> None:
        self.count += 1


def test_the_loop_body_allocates_nothing_with_wide_vectors() -> None:
    """The loop's tick as its process runs it (state in, controller, command and status
    out, in shared memory) over many ticks with a segment running on 2007 joints."""
    import tracemalloc

    from tmkit_control.shared import SharedArrays

    from tmkit_control import loop_process

    graph = arm_graph(extra=2000)
    joints = JointSet.from_graph(graph, acceleration=6.0)
    n = len(joints)
    config = LoopConfig.of(
        graph,
        joints=joints,
        end_effectors=("ee",),
        tracker=TrackerSettings(),
        controller=ControllerSettings(),
        period=DT,
        sim_time=False,
        busy_wait=0.0,
        priority=0,
        ring=4096,
    )
    shared = SharedArrays(loop_process.layout(n, 4096), create=True)
    try:
        ready = _Counter()
        loop = loop_process._Loop(config, shared, _NoPipe(), _NoPipe(), ready)
        q = np.zeros(n)
        q[:7] = ARM_HOME
        state = loop_process.state_lock(shared)
        state.begin()
        shared["state.q"][:] = q
        shared["state.meta"][:] = [0.0, 0.0, 1.0, 1.0]
        state.end()
        loop.tick(0.0, DT, DT)
        names = [*ARM_JOINTS, *(f"x{i}" for i in range(2000))]
        start = np.r_[ARM_HOME, np.zeros(2000)]
        spec = trajectory_spec(names, [start, start + 0.4])
        motion = build_motion(spec, joints, interpolation=Interpolation.QUINTIC)
        loop.controller.submit(Segment(motion, np.array([1.0]), np.array([0.1]), 1.0))
        meta = shared["state.meta"]

        def tick(i: int) -> None:
            meta[1] = i * DT  # a fresh joint state each tick
            loop.tick(i * DT, DT, DT)
            loop.between()

        for i in range(1, 100):
            tick(i)
        tracemalloc.start()
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for i in range(100, 400):
            tick(i)
        current, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert loop.controller.status.state is SegmentState.RUNNING and ready.count == 400
        assert current - before < 2048
        assert peak - before < 8192 < q.nbytes
    finally:
        shared.close()
