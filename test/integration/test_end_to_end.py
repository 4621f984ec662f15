"""End to end: the real default graph (recorder, scene, MuJoCo simulation in lockstep,
1 kHz controller on the simulation's time, planner), started by the launcher's own
session. A plan from /planner/plan (a real action client) is executed through
/control/execute; then every object's true pose (/sim/object_poses) is within 1 cm of
where the plan leaves it, upright, no object moved while it waited, every grasp
and release happened as planned, and the MCAP recording holds the whole run (every
simulated joint state, the grasps and releases, /tf, the actions' topics)."""

from __future__ import annotations

import math
import re
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.bag_runs import (
    NODE_TOPICS,
    log_of,
    messages_by_topic,
    start_player,
    start_recorder,
    wait_for_exit,
    wait_for_log,
)
from support.e2e_graph import (
    DOMAINS,
    SUSSMAN_START,
    ExecutionRun,
    GraphProbe,
    idle_displacements,
    latest_poses,
    lockstep_parameters,
    node_logs,
    object_tracks,
    plan_and_execute,
    plan_final_positions,
    running_graph,
    tilt,
)
from support.ros import NodeProcess, exclusive_domain, ros_env

from tmkit.bag import open_recording

pytestmark = pytest.mark.integration

HANDS = ("end_effector_grasp", "left_end_effector_grasp")
#: Largest distance of an object from where the plan leaves it, m (issue 6).
GOAL_TOLERANCE_M = 0.01
#: Largest horizontal distance of an object from where the plan puts it, m (the
#: benchmark's placement goal).
PLACEMENT_TOLERANCE_M = 0.005
#: Largest motion of an object while it waits for its turn (a knock, a slip), m.
IDLE_TOLERANCE_M = 0.005
#: Largest tilt of a block from resting on a face, rad.
TILT_TOLERANCE = math.radians(5.0)


@dataclass(frozen=True)
class Executed:
    """A problem planned and executed in the graph: the run, the true object poses at
    its end, the recording, the node logs and the start scene."""

    run: ExecutionRun
    final: dict[str, np.ndarray]
    recording: Path
    logs: Path
    start: Path


def execute_problem(out: Path, cache: Path, start: Path, **plan_fields: Any) -> Executed:
    """The graph on ``start`` (a ROS domain of its own), a plan for ``plan_fields``
    executed in it."""
    import rclpy
    from rclpy.context import Context
    from tf2_msgs.msg import TFMessage

    recording, logs = out / "recording.mcap", out / "logs"
    parameters = lockstep_parameters(recording, [start], cache)
    with exclusive_domain() as domain, pytest.MonkeyPatch.context() as patch:
        env = ros_env(domain)
        for key, value in env.items():
            patch.setenv(key, value)  # the launcher's probe joins the environment's domain
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        probe = GraphProbe(context)
        try:
            with running_graph(env, logs, parameters) as session:
                poses = probe.subscribe(TFMessage, "/sim/object_poses")
                run = plan_and_execute(probe, context, **plan_fields)
                session.check()
                final = latest_poses(poses[-5:])
        finally:
            probe.close()
            context.try_shutdown()
    assert run.plan.error_code == 0, run.plan.error_message
    assert run.execution is not None
    return Executed(run, final, recording, logs, start)


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sim-cache")


@pytest.fixture(scope="module")
def sussman(tmp_path_factory: pytest.TempPathFactory, cache: Path) -> Executed:
    """The Sussman anomaly planned and executed once for the tests of this module."""
    return execute_problem(
        tmp_path_factory.mktemp("sussman"), cache, SUSSMAN_START, domain="sussman"
    )


def check_run(executed: Executed) -> None:
    from tmkit_interfaces.action import Execute

    run, final, recording, logs = (
        executed.run,
        executed.final,
        executed.recording,
        executed.logs,
    )
    steps = run.plan.plan.steps
    result = run.execution
    where = f"\n{node_logs(logs)}"
    assert result.error_code == Execute.Result.SUCCESSFUL, result.error_string + where
    assert result.steps_completed == len(steps)
    assert run.feedback and run.feedback[-1].feedback.step_count == len(steps)

    # 1. Every object within 1 cm of where the plan leaves it, resting on a face.
    planned = plan_final_positions(run.plan.plan_text, [executed.start])
    assert set(final) == set(planned)
    for name, position in planned.items():
        error = float(np.linalg.norm(final[name][:3] - position))
        assert error <= GOAL_TOLERANCE_M, f"{name} is {error * 1000:.1f} mm from its goal"
        # where it was put; its height is where it rests (the plan releases a block
        # 2 mm over its support, so a stack's top block ends ~6 mm under the plan's pose)
        aside = float(np.linalg.norm(final[name][:2] - position[:2]))
        assert aside <= PLACEMENT_TOLERANCE_M, f"{name} is {aside * 1000:.1f} mm aside"
        angle = tilt(final[name][3:])
        off_face = abs(angle - round(angle / (math.pi / 2)) * math.pi / 2)
        assert off_face <= TILT_TOLERANCE, f"{name} rests {math.degrees(off_face):.1f}° tilted"

    # 2. Every grasp and release of the plan happened, each object where the plan put it.
    reparents = [
        (s.frame, s.new_parent) for step in steps for s in step.segments if s.kind == s.REPARENT
    ]
    grasps = [f for f, parent in reparents if parent in HANDS]
    sim_log, control_log = (logs / "sim.log").read_text(), (logs / "control.log").read_text()
    assert "mode lockstep" in sim_log and "(sim time, driven by joint states)" in control_log
    assert re.findall(r"grasped (\w+) with", sim_log) == grasps
    assert re.findall(r"released (\w+) ", sim_log) == [f for f, p in reparents if p not in HANDS]
    placed = re.findall(r"placed (\w+) ([\d.]+) mm from its plan pose", control_log)
    assert [f for f, _ in placed] == [f for f, p in reparents if p not in HANDS]
    assert all(float(mm) <= GOAL_TOLERANCE_M * 1000 for _, mm in placed), placed

    # 3. The recording: complete, every simulated joint state, the run's events.
    opened = open_recording(recording)
    assert opened.truncation is None  # closed with its summary when the graph stopped
    counts = {c.topic: opened.message_counts.get(i, 0) for i, c in opened.channels.items()}
    for topic in (
        "/tf",
        "/tf_static",
        "/robot_description",
        "/scene/graph",
        "/joint_commands",
        "/control/state",
        "/control/execute/_action/feedback",
        "/control/execute/_action/status",
        "/planner/plan/_action/feedback",
        "/planner/plan/_action/status",
    ):
        assert counts.get(topic, 0) > 0, topic
    assert counts["/scene/reparent"] == len(reparents)
    # in lockstep every step publishes one joint state (and one at the start)
    assert run.total_steps <= counts["/joint_states"] <= run.total_steps + 1
    assert counts["/clock"] >= run.total_steps

    # 4. Nothing was knocked, dropped or dragged along while it waited (the recording).
    tracks, events = object_tracks(recording)
    assert [(e.frame, e.new_parent) for _, e in events] == reparents
    moved = idle_displacements(tracks, events, HANDS)
    assert set(moved) == set(planned)
    assert max(moved.values()) <= IDLE_TOLERANCE_M, f"moved while waiting (m): {moved}"


def test_the_sussman_anomaly_is_planned_executed_and_recorded(sussman: Executed) -> None:
    actions = [s.action for s in sussman.run.plan.plan.steps]
    assert actions[0] == "UNSTACK block_c block_a" and actions[-1] == "STACK block_a block_b"
    check_run(sussman)


@pytest.mark.slow  # about 2.5 min here (the Sussman run: under 2)
def test_a_blocksworld_problem_is_planned_executed_and_recorded(
    tmp_path: Path, cache: Path
) -> None:
    start = DOMAINS / "blocks" / "blocks-3-start.robray"
    check_run(execute_problem(tmp_path, cache, start, domain="blocks", problem="blocks-3"))


@pytest.mark.parametrize(
    "window_s",
    [
        pytest.param(4.0, id="from-the-last-release"),
        pytest.param(None, id="whole", marks=pytest.mark.slow),  # 1-2 min more
    ],
)
def test_the_recording_replays_into_an_equal_recording(
    sussman: Executed,
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    window_s: float | None,
) -> None:
    """The run's recording played by the player node (its own /clock off: the recorded
    one is played) into a second recorder on an empty domain: the same topics and
    types, every message with the same bytes in the same order, with its timing. In CI
    from ``window_s`` before the run's last release to its end (and the latched state
    before it): how long the run goes on after it depends on the machine's speed;
    with --run-slow the whole run at twice the speed."""
    opened = open_recording(sussman.recording)
    duration_s = (opened.end_ns - opened.start_ns) / 1e9
    original = messages_by_topic(sussman.recording)
    released_s = (original["/scene/reparent"][-1].log_time_ns - opened.start_ns) / 1e9
    offset_s = 0.0 if window_s is None else round(max(0.0, released_s - window_s), 3)
    rate = 1.0 if window_s is not None else 2.0
    again = tmp_path / "again.mcap"
    recorder = start_recorder(
        node_env, tmp_path, again, name="recorder_again", exclude=list(NODE_TOPICS)
    )
    processes.append(recorder)
    wait_for_log(recorder, r"recording to ", 30)
    player = start_player(
        node_env,
        tmp_path,
        sussman.recording,
        rate=rate,
        start_offset=offset_s,
        publish_clock=False,
        wait_for_subscribers=True,
        exclude=list(NODE_TOPICS),
    )
    processes.append(player)
    assert wait_for_exit(player, (duration_s - offset_s) / rate + 120.0) == 0, log_of(player)
    assert recorder.stop(signal.SIGINT, timeout=30) == 0

    replayed = messages_by_topic(again)
    latched = {
        c.topic
        for c in opened.channels.values()
        if any(q.latched for q in c.offered_qos(opened.path))
    }
    first_ns = opened.start_ns + round(offset_s * 1e9)
    expected = {
        topic
        for topic, messages in original.items()
        if topic not in NODE_TOPICS and (topic in latched or messages[-1].log_time_ns >= first_ns)
    }
    assert set(replayed) == expected
    played = 0
    for topic in sorted(expected):
        before = [m.data for m in original[topic]]
        after = [m.data for m in original[topic] if m.log_time_ns >= first_ns]
        got = [m.data for m in replayed[topic]]
        assert replayed[topic][0].channel.type_name == original[topic][0].channel.type_name
        if topic in latched:  # the state before the offset first, then what came after
            assert len(got) >= max(1, len(after)) and got == before[-len(got) :], topic
        else:
            assert got == after, f"{topic}: {len(got)} replayed of {len(after)}"
        played += len(after)
    assert played > 1000 and len(replayed["/joint_states"]) > 500
    # the last release is in the window, and the timing is the recording's over the rate
    assert replayed["/scene/reparent"]
    window = [m.log_time_ns for m in original["/joint_states"] if m.log_time_ns >= first_ns]
    span = (window[-1] - window[0]) / 1e9 / rate
    states = replayed["/joint_states"]
    span_again = (states[-1].log_time_ns - states[0].log_time_ns) / 1e9
    assert abs(span_again - span) < 0.1 * span + 0.5
