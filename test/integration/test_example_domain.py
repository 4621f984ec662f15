"""The README's worked example of a new domain (examples/domain/) plans as the README
says: `tmkit plan` finds PICK then PLACE, writes a plan whose last reparent puts the
block on the goal coaster, and `tmkit render` draws it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tmkit.plan import read_plan
from tmkit.plan.model import Reparent

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "domain"


def tmkit(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


def test_the_worked_example_plans_and_renders(tmp_path: Path, node_env: dict[str, str]) -> None:
    plan_file, facts = tmp_path / "coaster.tmp", tmp_path / "facts.pddl"
    result = tmkit(
        "plan",
        *(str(EXAMPLE / f) for f in ("start.robray", "domain.pddl", "semantics.py")),
        "-g",
        str(EXAMPLE / "goal.robray"),
        "-o",
        str(plan_file),
        f"--write-facts={facts}",
        env=node_env,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    shown = result.stdout + result.stderr  # progress and summary go to stderr
    assert "PICK block coaster_a" in shown and "PLACE block coaster_b" in shown
    assert "(AT block coaster_a)" in facts.read_text()
    plan = read_plan(plan_file)
    assert [s.action for s in plan.steps if s.action] == [
        "PICK block coaster_a",
        "PLACE block coaster_b",
    ]
    reparents = [r for s in plan.steps for r in s.segments if isinstance(r, Reparent)]
    assert [(r.frame, r.new_parent) for r in reparents] == [
        ("block", "end_effector_grasp"),
        ("block", "coaster_b"),
    ]
    drawn = tmkit(
        "render",
        str(plan_file),
        "--scene",
        str(EXAMPLE / "start.robray"),
        "-o",
        str(tmp_path / "pictures"),
        "--no-video",
        env=node_env,
    )
    assert drawn.returncode == 0, drawn.stdout + drawn.stderr
    assert (tmp_path / "pictures" / "key_frames.png").stat().st_size > 10_000
