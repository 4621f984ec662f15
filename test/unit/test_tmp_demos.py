"""The demos' files: the blocksworld scenes are what their fixed-seed generator writes,
every demo scene gives valid task facts with our semantics (blocks on cells the right
hand reaches, towers at most three high), and each task has a plan."""

from __future__ import annotations

import importlib.util
from functools import cache
from pathlib import Path

import pytest

from tmkit.scene.compose import load_scene
from tmkit.semantics import load_semantics, task_problem
from tmkit.task import PlannerOptions, planner_named
from tmkit.task.domain_parser import parse_domain_file

DOMAINS = Path(__file__).resolve().parents[2] / "config" / "domains"
BLOCKS = DOMAINS / "blocks"
SUSSMAN = DOMAINS / "sussman"


def generator():
    spec = importlib.util.spec_from_file_location("generate_scenes", BLOCKS / "generate_scenes.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@cache
def semantics():
    return load_semantics(BLOCKS / "semantics.py")


@cache
def domain():
    return parse_domain_file(DOMAINS / "grid-blocksworld" / "domain.pddl")


def test_the_scene_files_are_the_generators() -> None:
    module = generator()
    assert module.main(["--check"]) == 0
    assert module.scenes(5, seed=5) == module.scenes(5, seed=5)
    assert module.scenes(5, seed=5) != module.scenes(5, seed=6)


def scenes():
    pairs = [(SUSSMAN / "sussman-start.robray", SUSSMAN / "sussman-goal.robray")]
    pairs += [
        (BLOCKS / f"blocks-{n}-start.robray", BLOCKS / f"blocks-{n}-goal.robray")
        for n in range(3, 9)
    ]
    return pairs


@pytest.mark.parametrize(("start", "goal"), scenes(), ids=lambda p: p.stem)
def test_each_demo_is_a_valid_task_with_a_plan(start: Path, goal: Path) -> None:
    start_scene = load_scene([start], load_meshes=False)
    goal_scene = load_scene([goal], load_meshes=False)
    config = start_scene.variables.default()
    task = task_problem(domain(), semantics(), start_scene, config, goal_scene=goal_scene)
    for scene in (start_scene, goal_scene):
        reach = set(semantics().objects(scene)[1][1:])
        for fact in semantics().scene_state(scene, scene.variables.default()):
            if fact[0] == "=" and fact[2].startswith("front_table__"):
                assert fact[2] in reach  # every block stands where the hand reaches
        for block in semantics().objects(scene)[0][1:]:
            assert len(scene.ancestors(block)) <= len(scene.ancestors("front_table")) + 3
    session = planner_named("smt").start(task, PlannerOptions(max_steps=16))
    try:
        result = session.next_plan(time_budget=120.0)
    finally:
        session.close()
    assert result.found, result.message
