"""The inputs of a planning run, given as the original TMKit's command line took them.

Input files are sorted by their extension (:func:`sort_inputs`): ``.urdf``, ``.robray``,
``.curly``, ``.tmk``, ``.tmks`` and ``.srdf`` files make the start scene, in the order
given; the first ``.pddl`` file is the task domain and the others are fact files (PDDL
problems whose objects, initial facts and goal are added to those computed from the
scenes); the ``.py`` file is the semantics. :func:`load_inputs` loads them, with an
optional start configuration from a plan file (``-q start.tmp``: its start ``m``/``p``
lines) and an optional goal scene (``-g goal.robray``, several files composed in order).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tmkit.errors import one_of
from tmkit.plan.model import PlanHeader
from tmkit.plan.text import read_plan
from tmkit.scene.compose import load_scene
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.semantics.loader import load_semantics
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.problem_parser import parse_problem_file
from tmkit.tmp.errors import TmpError
from tmkit.tmp.problem import TmpProblem

SCENE_SUFFIXES = (".urdf", ".robray", ".curly", ".tmk", ".tmks", ".srdf")
PDDL_SUFFIX = ".pddl"
SEMANTICS_SUFFIX = ".py"


@dataclass(frozen=True)
class InputFiles:
    """The input files by role, each in the order given."""

    scenes: tuple[str, ...]
    domain: str
    facts: tuple[str, ...]
    semantics: str


def sort_inputs(paths: Sequence[str | os.PathLike[str]]) -> InputFiles:
    """Input files sorted by extension (see the module docstring)."""
    scenes: list[str] = []
    pddl: list[str] = []
    semantics: list[str] = []
    for path in (str(p) for p in paths):
        suffix = Path(path).suffix.lower()
        if suffix in SCENE_SUFFIXES:
            scenes.append(path)
        elif suffix == PDDL_SUFFIX:
            pddl.append(path)
        elif suffix == SEMANTICS_SUFFIX:
            semantics.append(path)
        else:
            raise TmpError(
                f"'{path}': cannot tell what this input is from its extension",
                expected=one_of([*SCENE_SUFFIXES, PDDL_SUFFIX, SEMANTICS_SUFFIX]),
            )
    if not scenes:
        raise TmpError("no scene file given", expected="a .urdf or .robray file (the start scene)")
    if not pddl:
        raise TmpError("no PDDL domain given", expected="a .pddl file (the task domain)")
    if not semantics:
        raise TmpError("no semantics given", expected="a .py file (the domain semantics)")
    if len(semantics) > 1:
        raise TmpError(
            f"{len(semantics)} semantics files given: {', '.join(semantics)}",
            expected="one .py file",
        )
    return InputFiles(tuple(scenes), pddl[0], tuple(pddl[1:]), semantics[0])


def start_configuration(path: str | os.PathLike[str], scene: SceneGraph) -> Configuration:
    """The start configuration of a plan file (its first ``m`` line with one ``p`` line);
    variables it does not name keep their defaults."""
    plan = read_plan(path)
    if plan.start is None:
        raise TmpError(
            f"{path}: the file holds no start configuration",
            expected="an 'm VAR...' line followed by one 'p V...' line before any action",
        )
    table = scene.variables
    unknown = [name for name in plan.start.variables if name not in table]
    if unknown:
        raise TmpError(
            f"{path}: '{unknown[0]}' is not a variable of the start scene",
            expected=one_of(table.names),
        )
    return table.default().with_values(plan.start.as_dict())


def load_inputs(
    files: InputFiles,
    *,
    start_plan: str | os.PathLike[str] | None = None,
    goal_scenes: Sequence[str] = (),
    goal_facts: Sequence[str] = (),
    package_dirs: Sequence[str] = (),
) -> TmpProblem:
    """Load every input (each error names its file, line and column)."""
    domain = parse_domain_file(files.domain)
    fact_problems = tuple(parse_problem_file(f, domain) for f in files.facts)
    semantics = load_semantics(files.semantics)
    start_scene = load_scene(files.scenes, package_dirs=package_dirs)
    config = (
        start_configuration(start_plan, start_scene)
        if start_plan is not None
        else start_scene.variables.default()
    )
    goal_scene = (
        load_scene(goal_scenes, package_dirs=package_dirs, load_meshes=False)
        if goal_scenes
        else None
    )
    header = PlanHeader(
        semantics=(files.semantics,),
        task_domain=(files.domain, *files.facts),
        start_scene=files.scenes,
        goal_scene=tuple(goal_scenes),
    )
    return TmpProblem(
        domain=domain,
        semantics=semantics,
        start_scene=start_scene,
        start_config=config,
        goal_scene=goal_scene,
        fact_problems=fact_problems,
        goal_facts=tuple(goal_facts),
        header=header,
        name=Path(files.semantics).stem.replace("_", "-"),
    )
