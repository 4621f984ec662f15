"""``tmkit task``: plans as plan-file lines and IPC form, horizon, sizes, timings; errors
as one clear message, never a traceback."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tmkit.task.pipeline import load_problem
from tmkit.task.plans import Operator
from tmkit.task.validator import validate

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"


def _tmkit(*args: str) -> subprocess.CompletedProcess[str]:
    executable = shutil.which("tmkit")
    command = [executable] if executable else [sys.executable, "-m", "tmkit.cli.main"]
    return subprocess.run(
        [*command, "task", *args], capture_output=True, text=True, timeout=300, check=False
    )


def _plans(stdout: str) -> list[list[Operator]]:
    plans: list[list[Operator]] = []
    for line in stdout.splitlines():
        if line.startswith("# plan") or line.startswith("# alternate plan"):
            plans.append([])
        elif line.startswith("a "):
            name, *args = line.split()[1:]
            plans[-1].append(Operator(name, tuple(args)))
    return plans


@pytest.mark.parametrize("encoding", ["sequential", "parallel"])
def test_plans_are_printed_with_horizon_sizes_and_stages(encoding: str) -> None:
    domain, problem_file = DOMAINS / "blocksworld/domain.pddl", DOMAINS / "blocksworld/sussman.pddl"
    done = _tmkit(str(domain), str(problem_file), "--alternates", "2", "--encoding", encoding)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    problem, _ = load_problem(domain, problem_file)
    plans = _plans(out)
    assert len(plans) == 3 and len({tuple(p) for p in plans}) == 3
    assert all(validate(problem, p).valid for p in plans)
    assert "# plan: 6 steps, horizon " in out
    assert "# (unstack c a)" in out and "# ; cost = 6 (unit cost)" in out
    assert "# grounded: 24 actions, 19 boolean fluents" in out
    for stage in ("parse", "normalize", "ground", "encode", "search"):
        assert any(line.startswith(f"#   {stage}") for line in out.splitlines())


def test_fast_downward_from_the_command_line() -> None:
    done = _tmkit(
        str(DOMAINS / "grid-blocksworld/domain.pddl"),
        str(DOMAINS / "grid-blocksworld/sussman.pddl"),
        "--planner",
        "fast-downward",
    )
    assert done.returncode == 0, done.stderr
    assert (
        "a PICK-UP block_b front_table__1__-1" in done.stdout
        or "a UNSTACK block_c block_a" in done.stdout
    )


def test_no_plan_within_the_steps_has_its_own_exit_status() -> None:
    done = _tmkit(
        str(DOMAINS / "blocksworld/domain.pddl"),
        str(DOMAINS / "blocksworld/sussman.pddl"),
        "--encoding",
        "sequential",
        "--max-steps",
        "4",
    )
    assert done.returncode == 3
    assert "# no plan: no plan within steps: no plan within 4 steps" in done.stdout


def test_bad_input_is_one_message_with_file_line_and_column(tmp_path: Path) -> None:
    broken = tmp_path / "broken.pddl"
    broken.write_text(
        (DOMAINS / "blocksworld/domain.pddl")
        .read_text()
        .replace("(holding ?x)))", "(holdin ?x)))", 1)
    )
    done = _tmkit(str(broken), str(DOMAINS / "blocksworld/sussman.pddl"))
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert done.stderr.startswith(f"tmkit task: error: {broken}:")
    assert "undeclared predicate 'holdin'" in done.stderr and "expected one of:" in done.stderr
    missing = _tmkit(str(tmp_path / "nope.pddl"), str(DOMAINS / "blocksworld/sussman.pddl"))
    assert (
        missing.returncode == 1
        and "cannot read" in missing.stderr
        and "Traceback" not in missing.stderr
    )
    negative = _tmkit(
        str(DOMAINS / "blocksworld/domain.pddl"),
        str(DOMAINS / "blocksworld/sussman.pddl"),
        "--alternates",
        "-1",
    )
    assert negative.returncode == 1 and "--alternates must be at least 0" in negative.stderr
