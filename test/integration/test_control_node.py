"""The control node as a real process with the real MuJoCo simulation and scene node,
checked from this process over DDS: holding, following trajectories, rejections with
reasons, cancel, the 20 ms joint-state fault (a pause, a failure after 1 s), loop
statistics, and plans with a grasp of a block 2 cm from where the plan assumed it, with
and without the correction (in lockstep, deterministic whatever the machine's load)."""

from __future__ import annotations

import math
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.control_rig import (
    RIGHT_ARM,
    ControlProbe,
    Stepper,
    baxter_graph,
    go_neutral,
    pick_plan,
    start_rig,
)
from support.ros import NodeProcess

pytestmark = pytest.mark.integration

# On a loaded machine the paced simulation falls behind the wall clock (its real-time
# factor drops well below 1), so a controller on the wall clock would ask the simulated
# robot for faster motions than planned: these rigs run the controller on sim time
# (driven by the simulation's joint states). The fault test runs it on the wall clock.
SIM_TIME = ["use_sim_time:=true"]


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sim-cache")


@pytest.fixture
def probe(rclpy_context: Any) -> Iterator[ControlProbe]:
    probe = ControlProbe(rclpy_context)
    yield probe
    probe.close()


def trajectory_goal(points: list[tuple[float, list[float]]], velocities: bool = True) -> Any:
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = list(RIGHT_ARM[:4])
    for t, p in points:
        point = JointTrajectoryPoint(
            positions=p, time_from_start=Duration(sec=int(t), nanosec=round((t % 1) * 1e9))
        )
        if velocities:
            point.velocities = [0.0] * len(p)
        goal.trajectory.points.append(point)
    return goal


NEUTRAL4 = [0.0, -0.55, 0.0, 0.75]


def latest_state(probe: ControlProbe) -> Any:
    states = probe.received["/control/state"]
    probe.spin_until(lambda: states, 20.0, "controller state")
    return states[-1]


def test_holding_following_rejecting_and_canceling(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    processes: list[NodeProcess],
    probe: ControlProbe,
) -> None:
    from control_msgs.action import FollowJointTrajectory
    from sensor_msgs.msg import JointState

    from tmkit_interfaces.msg import ControllerState, LoopStatistics

    rig = start_rig(node_env, tmp_path, cache, control_params=SIM_TIME, started=processes)
    states = probe.subscribe(ControllerState, "/control/state")
    statistics = probe.subscribe(LoopStatistics, "/control/statistics")
    commands = probe.subscribe(JointState, "/joint_commands")

    # 1. No goal: it holds where the robot is (the scene's start: all zero).
    probe.spin_until(lambda: len(states) > 20, 30.0, "controller states")
    state = states[-1]
    assert state.holding and state.fault == ""
    index = {n: i for i, n in enumerate(state.joint_names)}
    measured = np.array(state.feedback.positions)
    np.testing.assert_allclose(measured[[index[n] for n in RIGHT_ARM]], 0.0, atol=0.01)
    probe.spin_for(0.5)
    held = np.array([c.position for c in commands[-100:]])
    assert len(held) == 100 and np.ptp(held, axis=0).max() < 1e-9
    go_neutral(probe)

    # 2. A cubic trajectory (positions and velocities) is followed within tolerance.
    goal = trajectory_goal(
        [(1.0, [0.3, -0.3, 0.2, 1.0]), (2.0, [0.0, -0.5, 0.0, 0.8]), (2.5, NEUTRAL4)]
    )
    feedback: list[Any] = []
    handle = probe.send(probe.follow, goal, feedback=feedback)
    assert handle.accepted
    result = probe.result(handle).result
    assert result.error_code == FollowJointTrajectory.Result.SUCCESSFUL, result.error_string
    assert feedback and list(feedback[-1].feedback.joint_names) == list(RIGHT_ARM[:4])
    final = np.array(latest_state(probe).feedback.positions)
    np.testing.assert_allclose(final[[index[n] for n in RIGHT_ARM[:4]]], NEUTRAL4, atol=0.01)

    # 3. Invalid goals are rejected at goal time; the reason is in the node's log.
    bad = {
        "unknown joint": trajectory_goal([(1.0, NEUTRAL4)]),
        "NaN": trajectory_goal([(1.0, [math.nan, 0.0, 0.0, 0.0])]),
        "too fast": trajectory_goal([(0.1, [1.5, -0.55, 0.0, 0.75])]),
        "outside the limits": trajectory_goal([(2.0, [0.0, -0.55, 0.0, 2.9])]),
        "decreasing time": trajectory_goal([(1.0, NEUTRAL4), (0.5, NEUTRAL4)]),
    }
    bad["unknown joint"].trajectory.joint_names[0] = "right_elbow"
    for what, goal in bad.items():
        assert not probe.send(probe.follow, goal).accepted, what
    log = rig.control.log()
    for reason in (
        "the trajectory names joint(s) the controller does not drive: right_elbow",
        "point 0, position 0: nan is not finite",
        "joint right_s0 would move at",
        "point 0, joint right_e1 at 2.9 is above its upper limit 2.618",
        "point 1 is at 0.5 s, not after point 0 at 1.0 s",
    ):
        assert reason in log, reason

    # 4. Cancel: it decelerates within the acceleration limit and holds.
    handle = probe.send(
        probe.follow, trajectory_goal([(4.0, [1.0, -0.3, 0.5, 1.5]), (8.0, NEUTRAL4)])
    )
    probe.spin_for(1.5)
    cancel = handle.cancel_goal_async()
    probe.spin_until(cancel.done, 10.0, "the cancel response")
    result = probe.result(handle)
    assert result.status == 5  # GoalStatus.STATUS_CANCELED
    assert result.result.error_code == FollowJointTrajectory.Result.SUCCESSFUL
    probe.spin_for(0.5)  # commands published before the result may still be arriving
    seen = len(commands)
    probe.spin_for(1.0)
    tail = np.array([c.position for c in commands[seen:]])
    assert len(tail) > 50 and np.ptp(tail, axis=0).max() < 1e-9  # at rest, holding
    assert latest_state(probe).holding

    # 5. Loop statistics on sim time: a tick per joint state, the QP solved in each.
    probe.spin_until(lambda: len(statistics) >= 2, 10.0, "loop statistics")
    window = max(statistics, key=lambda w: w.cycles)
    assert window.cycles > 100 and window.scheduling.startswith("driven by joint states (sim time)")
    assert 0.0 < window.qp_p50 <= window.qp_p99 and statistics[-1].total_cycles > 1000


def test_plans_rejected_with_the_reason(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    processes: list[NodeProcess],
    probe: ControlProbe,
) -> None:
    from tmkit_interfaces.action import Execute

    start_rig(node_env, tmp_path, cache, control_params=SIM_TIME, started=processes)
    go_neutral(probe)
    graph = baxter_graph()
    plan, _ = pick_plan(graph)

    def outcome(plan_msg: Any) -> Any:
        handle = probe.send(probe.execute, Execute.Goal(plan=plan_msg))
        assert handle.accepted
        result = probe.result(handle)
        assert result.status == 6  # aborted, before anything moved
        return result.result

    far = list(plan.start)
    far[graph.variables.index_of("right_e1")] += 0.3
    plan.start = far
    result = outcome(plan)
    assert result.error_code == Execute.Result.START_TOLERANCE_VIOLATED
    assert "the robot is not at the plan's start: joint right_e1" in result.error_string
    plan, _ = pick_plan(graph)
    plan.steps[0].segments[0].trajectory.joint_names[2] = "right_elbow"
    result = outcome(plan)
    assert result.error_code == Execute.Result.INVALID_JOINTS
    assert "step 0 (PICK-UP block_a), segment 0 names joint(s)" in result.error_string
    plan, _ = pick_plan(graph)
    plan.steps[0].segments[1].trajectory.points[1].positions[3] = math.nan
    result = outcome(plan)
    assert result.error_code == Execute.Result.INVALID_GOAL
    assert "segment 1: point 1, position 3: nan is not finite" in result.error_string
    plan, _ = pick_plan(graph)
    plan.steps[0].segments[2].frame = "block_z"
    result = outcome(plan)
    assert result.error_code == Execute.Result.INVALID_GOAL
    assert "reparent of unknown frame 'block_z'" in result.error_string


def test_stale_joint_states_pause_then_fail_and_hold(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    processes: list[NodeProcess],
    probe: ControlProbe,
) -> None:
    from control_msgs.action import FollowJointTrajectory
    from sensor_msgs.msg import JointState

    from tmkit_interfaces.msg import ControllerState, LoopStatistics

    rig = start_rig(node_env, tmp_path, cache, started=processes)  # wall clock, 20 ms
    states = probe.subscribe(ControllerState, "/control/state")
    commands = probe.subscribe(JointState, "/joint_commands")
    statistics = probe.subscribe(LoopStatistics, "/control/statistics")
    probe.spin_until(lambda: states and not states[-1].fault, 30.0, "a controller without fault")
    # The loop on the wall clock: about 1 kHz on absolute deadlines, with the scheduling
    # it got (figures of its timing are the benchmark's, not this test's).
    probe.spin_until(lambda: len(statistics) >= 2, 10.0, "loop statistics")
    window = statistics[-1]
    assert 900.0 < window.rate < 1100.0 and window.cycles > 800
    assert window.scheduling.startswith(("SCHED_FIFO", "SCHED_OTHER"))
    assert "any CPU" in window.scheduling and "CPU wake-up latency" in window.scheduling
    assert window.period_p50 == pytest.approx(0.001, rel=0.05) and window.qp_p50 > 0.0
    goal = trajectory_goal([(5.0, [1.0, -0.3, 0.5, 1.5])])
    from control_msgs.msg import JointTolerance

    goal.path_tolerance = [JointTolerance(name=n, position=-1.0) for n in RIGHT_ARM[:4]]
    handle = probe.send(probe.follow, goal)  # no path tolerance: the wall clock may outrun
    probe.spin_for(1.0)  # the simulation on a loaded machine
    os.kill(rig.sim.popen.pid, signal.SIGSTOP)  # the simulation stops: no more joint states
    stopped = time.monotonic()
    try:
        result = probe.result(handle, timeout=20.0).result
        assert result.error_code == FollowJointTrajectory.Result.PATH_TOLERANCE_VIOLATED
        assert "joint states stopped arriving (none for" in result.error_string
        age_ms = float(result.error_string.split("none for ")[1].split(" ms")[0])
        # Paused from the first tick past 20 ms; failed on the first past lost_timeout (1 s).
        assert 1000.0 < age_ms < 1100.0
        # The result and the state topic are separate streams: wait for the state that
        # reports the failure rather than assume it arrived before the result.
        probe.spin_until(
            lambda: "the motion failed; holding" in states[-1].fault,
            5.0,
            "the controller state reporting the failure",
        )
        faulted = [s for s in states if s.fault]
        assert faulted and "joint states stale" in faulted[0].fault
        assert "the motion pauses" in faulted[0].fault
        assert faulted[-1].holding
        probe.spin_for(1.0)
        seen = len(commands)
        probe.spin_for(0.5)
        tail = np.array([c.position for c in commands[seen:]])
        assert len(tail) > 50 and np.ptp(tail, axis=0).max() < 1e-9  # decelerated, holding
        assert time.monotonic() - stopped < 10.0
    finally:
        os.kill(rig.sim.popen.pid, signal.SIGCONT)
    probe.spin_until(lambda: not states[-1].fault, 20.0, "the fault to clear")
    assert states[-1].holding


def run_pick(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    processes: list[NodeProcess],
    context: Any,
    probe: ControlProbe,
    *,
    correct: bool,
) -> tuple[Any, np.ndarray, np.ndarray]:
    """The pick plan in lockstep with block_a 2 cm from where the scene has it; the
    result, and the block's pose before and after."""
    from tf2_msgs.msg import TFMessage

    from tmkit_interfaces.action import Execute

    start_rig(
        node_env,
        tmp_path,
        cache,
        lockstep=True,
        started=processes,
        sim_params=["object_offsets.block_a:=[0.02, 0.0, 0.0]"],
    )
    poses = probe.subscribe(TFMessage, "/sim/object_poses")
    stepper = Stepper(context)
    try:

        def block() -> np.ndarray | None:
            for message in reversed(poses):
                for t in message.transforms:
                    if t.child_frame_id == "block_a":
                        return np.array(
                            [
                                t.transform.translation.x,
                                t.transform.translation.y,
                                t.transform.translation.z,
                            ]
                        )
            return None

        before = probe.spin_until(block, 60.0, "block_a's pose")
        go_neutral(probe, timeout=300.0)
        graph = baxter_graph()
        np.testing.assert_allclose(
            before - graph.T_world("block_a")[:3, 3], [0.02, 0, 0], atol=2e-3
        )
        plan, _ = pick_plan(graph)
        handle = probe.send(probe.execute, Execute.Goal(plan=plan, disable_correction=not correct))
        assert handle.accepted
        result = probe.result(handle, timeout=300.0).result
        probe.spin_for(0.5)
        after = block()
        return result, before, after
    finally:
        stepper.close()


def test_grasp_of_a_displaced_block_succeeds_with_the_correction(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    processes: list[NodeProcess],
    rclpy_context: Any,
    probe: ControlProbe,
) -> None:
    from tmkit_interfaces.action import Execute

    result, before, after = run_pick(
        node_env, tmp_path, cache, processes, rclpy_context, probe, correct=True
    )
    assert result.error_code == Execute.Result.SUCCESSFUL, result.error_string
    assert result.steps_completed == 2
    assert result.max_workspace_error < 0.01  # the hand kept to the corrected target
    np.testing.assert_allclose(after[:2], before[:2], atol=0.02)  # lifted, not dragged
    assert after[2] - before[2] > 0.08  # the block came up with the hand


def test_the_same_grasp_misses_without_the_correction(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    processes: list[NodeProcess],
    rclpy_context: Any,
    probe: ControlProbe,
) -> None:
    from tmkit_interfaces.action import Execute

    result, _, _ = run_pick(
        node_env, tmp_path, cache, processes, rclpy_context, probe, correct=False
    )
    assert result.error_code == Execute.Result.GRASP_FAILED, result.error_string
    assert "the grasp of block_a missed" in result.error_string
    assert result.steps_completed == 0


def test_bad_parameters_and_no_scene_are_clear_exits(
    node_env: dict[str, str], tmp_path: Path, processes: list[NodeProcess]
) -> None:
    from support.control_rig import SCENE
    from support.ros import start_node

    bad = start_node(
        "tmkit_control",
        "control_node",
        node_env,
        tmp_path,
        name="bad_control",
        ros_args=["-p", f"scene_files:=['{SCENE}']", "-p", "acceleration_limit:=-1.0"],
    )
    processes.append(bad)
    assert bad.popen.wait(60) == 2
    assert "parameter acceleration_limit is -1.0" in bad.log()
    assert "Traceback" not in bad.log()
    lonely = start_node(
        "tmkit_control",
        "control_node",
        node_env,
        tmp_path,
        name="lonely_control",
        ros_args=["-p", "scene_timeout:=1.0"],
    )
    processes.append(lonely)
    assert lonely.popen.wait(60) == 2
    assert "/scene/get_scene did not answer within 1 s" in lonely.log()
    assert "Traceback" not in lonely.log()
