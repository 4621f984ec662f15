"""Inputs as the original's command line took them: files sorted by extension (scene
files in order, the domain then fact files, one semantics file), a start configuration
from a plan file, a goal scene; each mistake is one clear error."""

from __future__ import annotations

from pathlib import Path

import pytest

from tmkit.plan import PlanError
from tmkit.task import PddlError
from tmkit.tmp import TmpError
from tmkit.tmp.inputs import load_inputs, sort_inputs, start_configuration

REPO = Path(__file__).resolve().parents[2]
SUSSMAN = REPO / "config" / "domains" / "sussman"
START = str(SUSSMAN / "sussman-start.robray")
GOAL = str(SUSSMAN / "sussman-goal.robray")
DOMAIN = str(REPO / "config" / "domains" / "grid-blocksworld" / "domain.pddl")
SEMANTICS = str(REPO / "config" / "domains" / "blocks" / "semantics.py")


def test_files_are_sorted_by_extension_keeping_their_order() -> None:
    files = sort_inputs(["robot.urdf", "d.pddl", "s.py", "table.robray", "f1.pddl", "f2.pddl"])
    assert files.scenes == ("robot.urdf", "table.robray")
    assert files.domain == "d.pddl" and files.facts == ("f1.pddl", "f2.pddl")
    assert files.semantics == "s.py"


@pytest.mark.parametrize(
    ("paths", "message"),
    [
        (["a.robray", "d.pddl", "s.py", "notes.txt"], "cannot tell what this input is"),
        (["d.pddl", "s.py"], "no scene file"),
        (["a.robray", "s.py"], "no PDDL domain"),
        (["a.robray", "d.pddl"], "no semantics"),
        (["a.robray", "d.pddl", "s.py", "t.py"], "2 semantics files"),
    ],
)
def test_missing_or_unknown_inputs_are_refused(paths: list[str], message: str) -> None:
    with pytest.raises(TmpError, match=message):
        sort_inputs(paths)


@pytest.fixture(scope="module")
def sussman():
    files = sort_inputs([START, DOMAIN, SEMANTICS])
    return load_inputs(files, goal_scenes=[GOAL])


def test_the_sussman_inputs_load(sussman) -> None:
    assert sussman.semantics.operators == ("pick-up", "put-down", "stack", "unstack")
    assert sussman.start_scene["block_c"].parent == "block_a"
    assert sussman.goal_scene is not None and sussman.goal_scene["block_a"].parent == "block_b"
    assert sussman.start_config.vector.tolist() == [0.0] * len(sussman.start_scene.variables)
    assert sussman.header.start_scene == (START,) and sussman.header.goal_scene == (GOAL,)
    assert sussman.header.task_domain == (DOMAIN,) and sussman.header.semantics == (SEMANTICS,)


def test_a_start_configuration_from_a_plan_file(sussman, tmp_path: Path) -> None:
    path = tmp_path / "start.tmp"
    path.write_text("# start\nm right_s0 right_e1\np 0.25 1.0\n")
    config = start_configuration(path, sussman.start_scene)
    assert config["right_s0"] == 0.25 and config["right_e1"] == 1.0 and config["left_s0"] == 0.0
    path.write_text("m right_s9\np 0.25\n")
    with pytest.raises(TmpError, match="'right_s9' is not a variable of the start scene"):
        start_configuration(path, sussman.start_scene)
    path.write_text("a PICK-UP block_a\n")
    with pytest.raises(TmpError, match="holds no start configuration"):
        start_configuration(path, sussman.start_scene)
    path.write_text("m right_s0\np zero\n")
    with pytest.raises(PlanError) as caught:
        start_configuration(path, sussman.start_scene)
    assert caught.value.location is not None and caught.value.location.line == 2


def test_a_bad_fact_file_names_its_line(tmp_path: Path) -> None:
    facts = tmp_path / "facts.pddl"
    facts.write_text("(define (problem p) (:domain grid-blocksworld)\n  (:init (HOLDNIG a)))\n")
    with pytest.raises(PddlError) as caught:
        load_inputs(sort_inputs([START, DOMAIN, str(facts), SEMANTICS]))
    assert caught.value.location is not None and caught.value.location.line == 2
