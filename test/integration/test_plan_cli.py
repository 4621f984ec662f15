"""`tmkit plan` as a user runs it: the Sussman anomaly and blocksworld on the Baxter, with
our semantics and with an original-style script; the plan file, its header and the
task facts written; every plan checked by the task validator and the re-check; a start
configuration from a plan file; no plan, bad input and an interrupt each their exit."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tmkit.motion import verify_segment
from tmkit.plan import read_plan
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent
from tmkit.scene.compose import load_scene
from tmkit.task import validate
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.plans import Operator
from tmkit.task.problem_parser import parse_problem_file

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
DOMAINS = REPO / "config" / "domains"
SUSSMAN = DOMAINS / "sussman"
START = SUSSMAN / "sussman-start.robray"
GOAL = SUSSMAN / "sussman-goal.robray"
PDDL = DOMAINS / "grid-blocksworld" / "domain.pddl"
OURS = DOMAINS / "blocks" / "semantics.py"
LEGACY = DOMAINS / "legacy" / "tm-blocks.py"
FINGERS = (
    "r_gripper_l_finger",
    "r_gripper_l_finger_tip",
    "r_gripper_r_finger",
    "r_gripper_r_finger_tip",
)


def tmkit(*args: object, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", *map(str, args)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def operators(actions) -> list[Operator]:
    """Task operators of plan-file actions (integer words rejoin the name before them)."""
    out = []
    for action in actions:
        name, *words = action.split()
        args: list[str] = []
        for word in words:
            if args and word.lstrip("-").isdigit():
                args[-1] += f"__{word}"
            else:
                args.append(word)
        out.append(Operator(name, tuple(args)))
    return out


def check(plan_file: Path, facts_file: Path, start: Path) -> None:
    """The plan solves the task facts and passes the independent re-check."""
    plan = read_plan(plan_file)
    problem = parse_problem_file(facts_file, parse_domain_file(PDDL))
    report = validate(problem, operators(plan.actions))
    assert report.valid, report.message()
    scene = load_scene([start])
    config = scene.variables.default().with_values(plan.start.as_dict())
    for step in plan.steps:
        block = step.action.split()[1]
        touching = scene
        for finger in FINGERS:  # the grasp's contacts, allowed by the semantics
            touching = touching.allow_collision(block, finger)
        for segment in step.segments:
            if isinstance(segment, Reparent):
                scene = scene.reparent(segment.frame, segment.new_parent, config)
                touching = touching.reparent(segment.frame, segment.new_parent, config)
                continue
            if isinstance(segment, AllowedContacts):  # only the moved item's contacts
                assert all(block in pair for pair in segment.allow + segment.end), segment
                continue
            assert isinstance(segment, MotionSegment)
            result = verify_segment(touching, config, segment)
            assert result.ok, result.failure
            config = config.with_vector_at(scene.variables.indices(segment.variables), segment.end)


@pytest.mark.parametrize("semantics", [OURS, LEGACY], ids=["ours", "original-style"])
def test_the_sussman_anomaly(tmp_path: Path, semantics: Path) -> None:
    out, facts = tmp_path / "plan.tmp", tmp_path / "facts.pddl"
    run = tmkit("plan", START, PDDL, semantics, "-g", GOAL, "-o", out, f"--write-facts={facts}")
    assert run.returncode == 0, run.stderr
    text = out.read_text()
    assert f"# Semantics: {semantics}" in text and f"# Task Domain: {PDDL}" in text
    assert f"# Start Scene: {START}" in text and f"# Goal Scene: {GOAL}" in text
    plan = read_plan(out)
    assert plan.actions[0] == "UNSTACK block_c block_a"
    assert "PUT-DOWN block_c front_table -2 -2" in plan.actions
    assert plan.actions[-1] == "STACK block_a block_b"
    assert "(:goal" in facts.read_text()
    check(out, facts, START)
    assert "horizon" in run.stderr and "refined" in run.stderr  # progress and summary
    assert "verified" in run.stderr and "Traceback" not in run.stderr


def test_blocksworld_with_six_blocks(tmp_path: Path) -> None:
    start = DOMAINS / "blocks" / "blocks-6-start.robray"
    goal = DOMAINS / "blocks" / "blocks-6-goal.robray"
    out, facts = tmp_path / "plan.tmp", tmp_path / "facts.pddl"
    run = tmkit(
        "plan",
        start,
        PDDL,
        OURS,
        "-g",
        goal,
        "-o",
        out,
        f"--write-facts={facts}",
        "--steps",
        "16",
        "--seed",
        "3",
    )
    assert run.returncode == 0, run.stderr
    check(out, facts, start)


def test_the_plan_goes_to_stdout_and_a_start_comes_from_a_plan_file(tmp_path: Path) -> None:
    start = tmp_path / "start.tmp"
    start.write_text("m right_s0 right_e1\np -0.2 0.4\n")
    run = tmkit("plan", START, PDDL, OURS, "-g", GOAL, "-q", start, "--planner", "fast-downward")
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("# Task-motion plan")
    (tmp_path / "out.tmp").write_text(run.stdout)
    plan = read_plan(tmp_path / "out.tmp")
    assert plan.start.as_dict()["right_s0"] == -0.2 and plan.start.as_dict()["right_e1"] == 0.4
    arm = next(m for m in plan.motions() if "right_s0" in m.variables)
    assert arm.start[arm.variables.index("right_s0")] == -0.2


def test_no_plan_within_the_steps_is_exit_3(tmp_path: Path) -> None:
    facts = tmp_path / "facts.pddl"
    run = tmkit("plan", START, PDDL, OURS, "-g", GOAL, "--steps", "2", f"--write-facts={facts}")
    assert run.returncode == 3
    assert "no plan within steps" in run.stderr and "Traceback" not in run.stderr
    assert facts.exists()  # the task facts are written even so


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ((START, PDDL, "missing.py"), "cannot read semantics file missing.py"),
        ((START, PDDL), "no semantics given"),
        ((START, PDDL, OURS, "notes.txt"), "cannot tell what this input is"),
        ((START, PDDL, OURS, "--constraint", "clever"), "invalid choice"),
        ((START, PDDL, OURS, "-g", GOAL, "-m", "-1"), "motion_timeout"),
    ],
)
def test_bad_input_is_one_clear_error(args: tuple, words: str) -> None:
    run = tmkit("plan", *args)
    assert run.returncode in (1, 2), run.stderr
    assert words in run.stderr and "Traceback" not in run.stderr


def test_a_syntax_error_in_the_semantics_names_its_line(tmp_path: Path) -> None:
    broken = tmp_path / "broken.py"
    broken.write_text("import tmsmtpy as tm\n\ndef f(scene, config:\n    return []\n")
    run = tmkit("plan", START, PDDL, broken, "-g", GOAL)
    assert run.returncode == 1
    assert f"{broken}:3:" in run.stderr and "syntax error" in run.stderr
    assert "Traceback" not in run.stderr


def test_an_interrupt_cancels_and_exits_130(tmp_path: Path) -> None:
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tmkit.cli.main",
            "plan",
            START,
            PDDL,
            OURS,
            "--goal-fact",
            "(= (POSITION block_a) block_b)",
            "-m",
            "0.002",
            "--constraint",
            "plan",
            "-v",
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert process.stderr is not None
    line = ""
    while " motion " not in line:  # wait for the motion phase
        line = process.stderr.readline()
        assert line, "the planner ended before planning motion"
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    began = time.monotonic()
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130, err
    assert time.monotonic() - began < 5.0, err
    assert "canceled" in err and "Traceback" not in err
