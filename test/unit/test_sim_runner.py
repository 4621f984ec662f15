"""The simulation thread of the node (ROS-free): lockstep steps on request, paced steps
follow the (given) clock, commands reach the servos before the next step, published
time never runs backwards, grasp requests, and the lockstep handshake with a
controller."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from support.ros import wait_until
from support.sim_scenes import GANTRY_GAINS, gantry_scene
from tmkit_sim.runner import MAX_STEPS, Rates, SimRunner

from tmkit.sim import SimError, SimModel, SimOptions, Simulation, build_model
from tmkit.sim.options import parse_gains


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> SimModel:
    graph = gantry_scene(tmp_path_factory.mktemp("gantry"))
    options = SimOptions(
        cache_dir=tmp_path_factory.mktemp("cache"), gains=parse_gains(GANTRY_GAINS)
    )
    return build_model(graph, options)


class Sink:
    """Collects what the thread publishes (the node's publishers stand here)."""

    def __init__(self) -> None:
        self.buffers = (np.zeros(2), np.zeros(2), np.zeros(2))  # the gantry's 2 joints
        self.joints: list[tuple[int, np.ndarray]] = []
        self.clocks: list[int] = []
        self.poses: list[tuple[int, np.ndarray]] = []
        self.on_joints = None

    def joint_buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.buffers

    def joint_states(self, stamp_ns: int) -> None:
        self.joints.append((stamp_ns, self.buffers[0].copy()))
        if self.on_joints is not None:
            self.on_joints()

    def clock(self, stamp_ns: int) -> None:
        self.clocks.append(stamp_ns)

    def objects(self, stamp_ns: int, poses: np.ndarray) -> None:
        self.poses.append((stamp_ns, poses.copy()))


class Log:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def info(self, message: str) -> None:
        self.lines.append(("info", message))

    def warning(self, message: str) -> None:
        self.lines.append(("warning", message))

    def error(self, message: str) -> None:
        self.lines.append(("error", message))


@pytest.fixture
def parts(model: SimModel):  # type: ignore[no-untyped-def]
    runners: list[SimRunner] = []

    def make(lockstep: bool, **kwargs: object) -> tuple[SimRunner, Sink, Log]:
        sink, log = Sink(), Log()
        runner = SimRunner(Simulation(model), sink, log, Rates(1, 1, 10), lockstep, **kwargs)  # type: ignore[arg-type]
        runners.append(runner)
        runner.start()
        return runner, sink, log

    yield make
    for runner in runners:
        runner.stop()


def test_lockstep_steps_on_request_and_publishes_each_step(parts) -> None:  # type: ignore[no-untyped-def]
    runner, sink, _ = parts(lockstep=True)
    wait_until(lambda: sink.joints, 5, "the first joint state")
    time.sleep(0.1)
    assert runner.sim.steps == 0 and len(sink.joints) == 1  # nothing happens unasked
    stamp = runner.request("step", 25).wait(10)
    assert stamp == 25_000_000 and runner.sim.steps == 25
    stamps = [s for s, _ in sink.joints]
    assert stamps == [k * 1_000_000 for k in range(26)]
    assert sink.clocks == stamps
    assert [s for s, _ in sink.poses] == [0, 10_000_000, 20_000_000]
    assert runner.request("step", 0).wait(5) == 25_000_000
    with pytest.raises(SimError, match="at most"):
        runner.request("step", MAX_STEPS + 1).wait(5)


def test_commands_reach_the_servos_before_the_next_step(parts) -> None:  # type: ignore[no-untyped-def]
    runner, sink, _ = parts(lockstep=True)
    runner.mailbox.put(["carriage"], [0.2], [])
    runner.request("step", 1).wait(5)
    index = runner.sim.model.graph.variables.index["carriage"]
    assert runner.sim.targets[index] == 0.2
    runner.request("step", 1500).wait(20)
    assert sink.joints[-1][1][runner.sim.joint_names.index("carriage")] == pytest.approx(
        0.2, abs=1e-3
    )


def test_reset_restarts_physics_but_not_time(parts) -> None:  # type: ignore[no-untyped-def]
    runner, sink, _ = parts(lockstep=True)
    runner.mailbox.put(["carriage"], [0.2], [])
    runner.request("step", 100).wait(5)
    stamp = runner.request("reset").wait(5)
    assert stamp == 100_000_000 and runner.sim.steps == 0
    assert sink.joints[-1][0] == 100_000_000  # the reset state is published at once
    runner.request("step", 10).wait(5)
    stamps = [s for s, _ in sink.joints]
    assert stamps == sorted(stamps) and stamps[-1] == 110_000_000
    # the command was dropped with the reset: the servos hold the start again
    assert runner.sim.targets[runner.sim.model.graph.variables.index["carriage"]] == 0.0


def test_paced_steps_follow_the_clock(parts) -> None:  # type: ignore[no-untyped-def]
    now = [100.0]
    runner, sink, _ = parts(lockstep=False, clock=lambda: now[0])
    wait_until(lambda: sink.joints, 5, "the first joint state")
    time.sleep(0.05)
    assert runner.sim.steps == 0  # the (given) clock has not moved
    now[0] += 0.040
    wait_until(lambda: runner.sim.steps == 40, 5, "40 steps")
    time.sleep(0.05)
    assert runner.sim.steps == 40
    with pytest.raises(SimError, match="mode paced"):
        runner.request("step", 5).wait(5)
    qpos = runner.request("snapshot").wait(5)
    assert qpos.shape == (runner.sim.m.nq,)


def test_reparent_requests_grasp_and_release(parts) -> None:  # type: ignore[no-untyped-def]
    runner, _, log = parts(lockstep=True)
    assert runner.request("reparent", ("block_a", "grasp")).wait(5) == (
        "grasped block_a with lift (now under grasp)"
    )
    assert runner.sim.attached("block_a") == "lift"
    assert runner.request("parents", {"block_a": "table", "block_b": "table"}).wait(5) == [
        "released block_a (now under table)",
        None,
    ]
    with pytest.raises(SimError, match="unknown parent frame"):
        runner.request("reparent", ("block_a", "moon")).wait(5)
    assert ("info", "grasped block_a with lift (now under grasp)") in log.lines
    assert any(level == "warning" and "moon" in text for level, text in log.lines)


def test_lockstep_handshake_waits_for_a_command_after_each_state(parts) -> None:  # type: ignore[no-untyped-def]
    # no controller: every step waits its timeout and counts a miss
    runner, _, _ = parts(lockstep=True, command_timeout=0.02)
    began = time.monotonic()
    runner.request("step", 5).wait(5)
    assert time.monotonic() - began >= 0.09 and runner.sync_misses == 5
    # a controller answering every state from its own thread: no misses
    runner2, sink2, _ = parts(lockstep=True, command_timeout=2.0)
    answers = threading.Semaphore(0)

    def controller() -> None:
        while answers.acquire(timeout=5):
            time.sleep(0.002)  # it takes a moment to answer
            runner2.mailbox.put(["carriage"], [0.1], [])

    worker = threading.Thread(target=controller, daemon=True)
    worker.start()
    sink2.on_joints = answers.release
    answers.release()  # the state published at the start, before the controller listened
    runner2.request("step", 20).wait(30)
    assert runner2.sync_misses == 0 and runner2.mailbox.received >= 20


def test_paced_sync_waits_for_an_answering_controller_and_not_for_a_silent_one(parts) -> None:  # type: ignore[no-untyped-def]
    now = [100.0]
    runner, sink, _ = parts(lockstep=False, clock=lambda: now[0], command_timeout=0.5)
    wait_until(lambda: sink.joints, 5, "the first joint state")
    now[0] += 0.030  # no controller yet: the simulation runs free
    wait_until(lambda: runner.sim.steps == 30, 5, "30 free steps")
    assert runner.sync_misses == 0
    runner.mailbox.put(["carriage"], [0.1], [])  # a controller speaks: steps wait for it
    now[0] += 0.020
    wait_until(lambda: runner.sim.steps == 31, 5, "the step its command answered")
    time.sleep(0.1)
    assert runner.sim.steps == 31  # held back: waiting for the answer to the new state
    for k in range(5):  # each answer lets one more step go
        runner.mailbox.put(["carriage"], [0.1], [])
        wait_until(lambda k=k: runner.sim.steps == 32 + k, 5, "one more step")
    # the controller falls silent: one wait times out, then the steps run free
    wait_until(lambda: runner.sync_misses == 1, 5, "the missed wait")
    now[0] += 0.010
    wait_until(lambda: runner.sim.steps >= 50, 5, "free steps again")
    assert runner.sync_misses == 1


def test_a_failing_request_does_not_stop_the_thread(parts) -> None:  # type: ignore[no-untyped-def]
    runner, _, _ = parts(lockstep=True)
    with pytest.raises(SimError, match="unknown request"):
        runner.request("dance").wait(5)
    assert runner.request("step", 3).wait(5) == 3_000_000
