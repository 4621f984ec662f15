"""The README's examples run as a user runs them: examples/plan_and_execute.py (two action
clients, nothing from tmkit) as a subprocess against the real default graph, its exit
codes (0 done, 1 the server's error, 2 no server) and what it prints."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
from support.control_rig import Stepper
from support.e2e_graph import SUSSMAN_START, lockstep_parameters, node_logs, running_graph
from support.ros import REPO_ROOT

pytestmark = pytest.mark.integration

EXAMPLE = REPO_ROOT / "examples" / "plan_and_execute.py"
#: The plan summary line the example prints.
PLAN_SUMMARY = re.compile(
    r"^plan: (\d+) steps, (\d+) task plans tried, [\d.]+ s \(task [\d.]+ s, motion [\d.]+ s\)$",
    re.MULTILINE,
)


def run_example(
    env: dict[str, str], args: Sequence[str], timeout: float
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(EXAMPLE), *args],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def check_sussman_plan(output: str) -> None:
    summary = PLAN_SUMMARY.search(output)
    assert summary, output
    assert int(summary.group(1)) == 6 and int(summary.group(2)) >= 1
    # its feedback, then the plan file it got, the Sussman anomaly's six actions
    assert re.search(r"^  plan: (task|motion) +horizon", output, re.MULTILINE), output
    actions = re.findall(r"^a (.+)$", output, re.MULTILINE)
    assert len(actions) == 6
    assert actions[0] == "UNSTACK block_c block_a" and actions[-1] == "STACK block_a block_b"


def test_plan_only_against_the_graph_and_its_error_exits(
    node_env: dict[str, str], tmp_path: Path
) -> None:
    # no graph yet: no server answers (exit 2)
    lonely = run_example(node_env, ["--plan-only"], timeout=120)
    assert lonely.returncode == 2, lonely.stdout + lonely.stderr
    assert "error: no action server /planner/plan (is the graph running?)" in lonely.stderr
    assert "Traceback" not in lonely.stderr

    # the graph as shipped (the simulation paced to the wall clock)
    parameters = {
        "recorder": {"output": str(tmp_path / "recording.mcap")},
        "scene": {
            "scene_files": [str(SUSSMAN_START)],
            "state_file": str(tmp_path / "scene_state.json"),
        },
    }
    with running_graph(node_env, tmp_path / "logs", parameters) as session:
        done = run_example(node_env, ["--domain", "sussman", "--plan-only"], timeout=600)
        assert done.returncode == 0, done.stdout + done.stderr + node_logs(tmp_path / "logs")
        check_sussman_plan(done.stdout)
        assert "execute:" not in done.stdout

        # a goal the planner refuses: its code and reason (exit 1)
        unknown = run_example(node_env, ["--domain", "juggling", "--plan-only"], timeout=120)
        assert unknown.returncode == 1, unknown.stdout + unknown.stderr
        assert "planning failed (-2): " in unknown.stderr
        assert "no domain 'juggling'" in unknown.stderr
        session.check()


@pytest.mark.slow  # the execution takes 1-2 min of lockstep simulation here
def test_plan_and_execute_against_the_graph(
    node_env: dict[str, str], tmp_path: Path, rclpy_context: Any
) -> None:
    """The whole example: the plan executed in the simulation (lockstep, stepped from
    this process while the example runs)."""
    parameters = lockstep_parameters(
        tmp_path / "recording.mcap", [SUSSMAN_START], tmp_path / "sim-cache"
    )
    with running_graph(node_env, tmp_path / "logs", parameters) as session:
        stepper = Stepper(rclpy_context)
        try:
            done = run_example(node_env, ["--domain", "sussman"], timeout=1200)
        finally:
            stepper.close()
        session.check()
    output = done.stdout
    assert done.returncode == 0, output + done.stderr + node_logs(tmp_path / "logs")
    check_sussman_plan(output)
    steps = re.findall(r"^  execute: step (\d+)/6 ", output, re.MULTILINE)
    assert steps and sorted({int(s) for s in steps}) == [1, 2, 3, 4, 5, 6]
    final = re.search(
        r"^executed (\d+) steps in ([\d.]+) s, largest tracking error ([\d.]+) mrad$",
        output,
        re.MULTILINE,
    )
    assert final, output
    assert int(final.group(1)) == 6 and float(final.group(2)) > 0.0
