"""End to end: the real default graph (recorder, scene, MuJoCo simulation in lockstep,
1 kHz controller on the simulation's time, planner), started by the launcher's own
session. A plan from /planner/plan (a real action client) is executed through
/control/execute; then every object's true pose (/sim/object_poses) is within 1 cm of
where the plan leaves it, upright, no object moved while no hand held it, every grasp
and release happened as planned, and the MCAP recording holds the whole run (every
simulated joint state, the grasps and releases, /tf, the actions' topics)."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.e2e_graph import (
    DOMAINS,
    SUSSMAN_START,
    ExecutionRun,
    GraphProbe,
    largest_unheld_motion,
    latest_poses,
    lockstep_parameters,
    node_logs,
    object_tracks,
    plan_and_execute,
    plan_final_positions,
    running_graph,
    tilt,
)

from tmkit.bag import open_recording

pytestmark = pytest.mark.integration

HANDS = ("end_effector_grasp", "left_end_effector_grasp")
#: Largest distance of an object from where the plan leaves it, m (issue 6).
GOAL_TOLERANCE_M = 0.01
#: Largest motion of an object no hand holds (a knock, a slip after a release), m.
UNHELD_TOLERANCE_M = 0.01
#: Largest tilt of a block from resting on a face, rad.
TILT_TOLERANCE = math.radians(5.0)


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sim-cache")


@pytest.fixture
def probe(rclpy_context: Any) -> Iterator[GraphProbe]:
    probe = GraphProbe(rclpy_context)
    yield probe
    probe.close()


def run_problem(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    context: Any,
    probe: GraphProbe,
    start_scene: Path,
    **plan_fields: Any,
) -> tuple[ExecutionRun, dict[str, np.ndarray], Path, Path]:
    """The graph on ``start_scene``, a plan for ``plan_fields`` executed in it: the
    run, the true object poses at the end, the recording and the log directory."""
    from tf2_msgs.msg import TFMessage

    recording, logs = tmp_path / "recording.mcap", tmp_path / "logs"
    parameters = lockstep_parameters(recording, [start_scene], cache)
    with running_graph(node_env, logs, parameters) as session:
        poses = probe.subscribe(TFMessage, "/sim/object_poses")
        run = plan_and_execute(probe, context, **plan_fields)
        session.check()
        final = latest_poses(poses[-5:])
    assert run.plan.error_code == 0, run.plan.error_message
    assert run.execution is not None
    return run, final, recording, logs


def check_run(
    run: ExecutionRun, final: dict[str, np.ndarray], recording: Path, logs: Path, start: Path
) -> None:
    from tmkit_interfaces.action import Execute

    steps = run.plan.plan.steps
    result = run.execution
    where = f"\n{node_logs(logs)}"
    assert result.error_code == Execute.Result.SUCCESSFUL, result.error_string + where
    assert result.steps_completed == len(steps)
    assert run.feedback and run.feedback[-1].feedback.step_count == len(steps)

    # 1. Every object within 1 cm of where the plan leaves it, resting on a face.
    planned = plan_final_positions(run.plan.plan_text, [start])
    assert set(final) == set(planned)
    for name, position in planned.items():
        error = float(np.linalg.norm(final[name][:3] - position))
        assert error <= GOAL_TOLERANCE_M, f"{name} is {error * 1000:.1f} mm from its goal"
        angle = tilt(final[name][3:])
        off_face = abs(angle - round(angle / (math.pi / 2)) * math.pi / 2)
        assert off_face <= TILT_TOLERANCE, f"{name} rests {math.degrees(off_face):.1f}° tilted"

    # 2. Every grasp and release of the plan happened, each object where the plan put it.
    reparents = [
        (s.frame, s.new_parent) for step in steps for s in step.segments if s.kind == s.REPARENT
    ]
    grasps = [f for f, parent in reparents if parent in HANDS]
    sim_log = (logs / "sim.log").read_text()
    assert re.findall(r"grasped (\w+) with", sim_log) == grasps
    assert re.findall(r"released (\w+) ", sim_log) == [f for f, p in reparents if p not in HANDS]
    placed = re.findall(
        r"placed (\w+) ([\d.]+) mm from its plan pose", (logs / "control.log").read_text()
    )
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

    # 4. Nothing was knocked, dropped or slid while no hand held it (from the recording).
    tracks, events = object_tracks(recording)
    assert [(e.frame, e.new_parent) for _, e in events] == reparents
    for name in planned:
        moved = largest_unheld_motion(tracks[name], events, name, HANDS)
        assert moved <= UNHELD_TOLERANCE_M, f"{name} moved {moved * 1000:.1f} mm unheld"


def test_the_sussman_anomaly_is_planned_executed_and_recorded(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    rclpy_context: Any,
    probe: GraphProbe,
) -> None:
    run, final, recording, logs = run_problem(
        node_env, tmp_path, cache, rclpy_context, probe, SUSSMAN_START, domain="sussman"
    )
    actions = [s.action for s in run.plan.plan.steps]
    assert actions[0] == "UNSTACK block_c block_a" and actions[-1] == "STACK block_a block_b"
    check_run(run, final, recording, logs, SUSSMAN_START)


def test_a_blocksworld_problem_is_planned_executed_and_recorded(
    node_env: dict[str, str],
    tmp_path: Path,
    cache: Path,
    rclpy_context: Any,
    probe: GraphProbe,
) -> None:
    start = DOMAINS / "blocks" / "blocks-3-start.robray"
    run, final, recording, logs = run_problem(
        node_env, tmp_path, cache, rclpy_context, probe, start, domain="blocks", problem="blocks-3"
    )
    check_run(run, final, recording, logs, start)
