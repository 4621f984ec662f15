"""The registry of the planner node's domains: the shipped file reads and loads, every
mistake in a registry names its file, line and column, and a request becomes the right
planning problem (or a clear error for names that are not registered)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from tmkit.tmp import ConstraintMode, TmpError, TmpOptions
from tmkit.tmp.domains import read_registry
from tmkit.tmp.registered import load_domain

REPO = Path(__file__).resolve().parents[2]
REGISTRY = REPO / "config" / "planner_domains.yaml"


def test_the_shipped_registry_reads() -> None:
    domains = read_registry(REGISTRY)
    assert set(domains) == {"sussman", "sussman-legacy", "blocks", "table"}
    sussman = domains["sussman"]
    assert sussman.default_problem == "sussman" and "c-aside" in sussman.problems
    assert sussman.semantics.endswith("domains/blocks/semantics.py")
    assert Path(sussman.pddl).is_file() and all(Path(f).is_file() for f in sussman.scene_files)
    assert sussman.problems["sussman-from-file"].start_scene
    assert sussman.problems["c-aside"].goal_facts == ("(= (POSITION block_a) block_b)",)
    assert set(domains["blocks"].problems) >= {f"blocks-{n}" for n in range(3, 9)}
    assert domains["blocks"].defaults == {"max_steps": 16}


def registry(tmp_path: Path, text: str) -> Path:
    for name in ("scene.robray", "domain.pddl", "semantics.py", "goal.robray"):
        (tmp_path / name).write_text("")
    path = tmp_path / "domains.yaml"
    path.write_text(textwrap.dedent(text))
    return path


GOOD = textwrap.dedent("""
    domains:
      d:
        scene_files: [scene.robray]
        pddl: domain.pddl
        semantics: semantics.py
        problems:
          p: {goal_scene: [goal.robray]}
        defaults: {constraint: collision, motion_timeout: 2}
""")


def test_paths_are_relative_to_the_file_and_options_typed(tmp_path: Path) -> None:
    spec = read_registry(registry(tmp_path, GOOD))["d"]
    assert spec.scene_files == (str(tmp_path / "scene.robray"),)
    assert spec.default_problem == "p"
    assert spec.defaults == {"constraint": ConstraintMode.COLLISION, "motion_timeout": 2.0}
    assert TmpOptions().with_(**spec.defaults).motion_timeout == 2.0


@pytest.mark.parametrize(
    ("change", "line", "words"),
    [
        (("pddl: domain.pddl", "pdl: domain.pddl"), 5, "unknown key 'pdl'"),
        (("semantics.py", "nowhere.py"), 6, "no such file 'nowhere.py'"),
        (("motion_timeout: 2", "motion_timeout: -2"), 9, "motion_timeout"),
        (("constraint: collision", "constraint: clever"), 9, "unknown constraint mode"),
        (("[goal.robray]", "goal.robray"), 8, "must be a list"),
        (("problems:", "default_problem: q\n    problems:"), 7, "default_problem 'q'"),
    ],
)
def test_mistakes_name_their_line(
    tmp_path: Path, change: tuple[str, str], line: int, words: str
) -> None:
    path = registry(tmp_path, GOOD.replace(*change))
    with pytest.raises(TmpError) as caught:
        read_registry(path)
    error = caught.value
    assert words in error.message
    assert error.location is not None and error.location.file == str(path)
    assert error.location.line == line


def test_an_empty_or_missing_registry_is_refused(tmp_path: Path) -> None:
    with pytest.raises(TmpError, match="empty"):
        read_registry(registry(tmp_path, ""))
    with pytest.raises(TmpError, match="no such file"):
        read_registry(tmp_path / "absent.yaml")
    with pytest.raises(TmpError, match="has no 'pddl'"):
        read_registry(registry(tmp_path, GOOD.replace("pddl: domain.pddl", "")))


@pytest.fixture(scope="module")
def sussman():
    return load_domain(read_registry(REGISTRY)["sussman"])


def test_a_request_becomes_its_problem(sussman) -> None:
    problem = sussman.problem()  # the default problem, from the domain's scene
    assert problem.goal_scene is not None and problem.goal_scene["block_a"].parent == "block_b"
    assert problem.start_scene is sussman.scene
    assert problem.header.goal_scene[0].endswith("sussman-goal.robray")
    aside = sussman.problem("c-aside", goal_facts=["(CLEAR block_c)"])
    assert aside.goal_scene is None
    assert aside.goal_facts == ("(= (POSITION block_a) block_b)", "(CLEAR block_c)")
    named = sussman.problem("c-aside", goal_scene="tower")
    assert named.goal_scene is not None
    own = sussman.problem("sussman-from-file")
    # The problem's own start scene: here the domain's files, so the loaded graph is shared.
    assert own.start_scene is not None and own.start_scene["block_c"].parent == "block_a"
    assert sussman.options(TmpOptions(max_steps=4)).max_steps == 10  # the domain's default


def test_unregistered_names_are_errors(sussman) -> None:
    with pytest.raises(TmpError, match="has no problem 'tower-of-ten'") as caught:
        sussman.problem("tower-of-ten")
    assert "c-aside" in str(caught.value)
    with pytest.raises(TmpError, match="has no goal scene 'pyramid'"):
        sussman.problem(goal_scene="pyramid")


# Regressions found by fuzzing (test/fuzz/test_fuzz_registry.py).
def test_a_path_too_long_for_the_system_is_a_located_error(tmp_path: Path) -> None:
    """This raised a raw OSError (file name too long)."""
    path = tmp_path / "r.yaml"
    path.write_text(
        "domains:\n  d: {scene_files: [" + "a" * 5000 + "], pddl: r.yaml, semantics: r.yaml}\n"
    )
    with pytest.raises(TmpError, match="no such file") as info:
        read_registry(path)
    assert info.value.location is not None and info.value.location.line == 2


def test_an_empty_or_deeply_nested_registry_is_located(tmp_path: Path) -> None:
    path = tmp_path / "r.yaml"
    path.write_text("\n")
    with pytest.raises(TmpError, match="empty") as info:
        read_registry(path)
    assert info.value.location is not None
    path.write_text("domains: " + "{a: " * 3000 + "}" * 3000 + "\n")
    with pytest.raises(TmpError, match="nested more than") as info:
        read_registry(path)
    assert info.value.location is not None
