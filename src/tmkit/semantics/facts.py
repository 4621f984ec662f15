"""The task problem of a scene: objects, initial facts and goal from the semantics.

:func:`task_problem` asks the semantics for the objects of the start scene (and of the
goal scene, so that goal places exist), the facts of the start scene at the start
configuration, and the goal facts of the goal scene, and adds what PDDL fact files
give (objects, initial facts, goal) and goal facts written in PDDL. It checks each part
where it comes from: an invalid fact from ``scene_state`` is reported as that function's
(``scene_state gave an invalid fact: init[3]: ...``), one from a fact file with its file,
line and column.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.semantics.errors import SemanticsError
from tmkit.semantics.registry import DomainSemantics
from tmkit.task.errors import FactError
from tmkit.task.facts import goal_from_text, problem_from_facts
from tmkit.task.model import Domain, Problem, Truth
from tmkit.task.writer import format_formula


def object_groups(value: Sequence[Any], origin: str, role: str) -> list[list[str]]:
    """``[[TYPE, name...], ...]`` with nested name lists flattened (the original returned
    ``[["BLOCK", ["a", "b"]], ...]``)."""
    groups: list[list[str]] = []
    for index, group in enumerate(value):
        if isinstance(group, str) or not isinstance(group, Sequence) or not group:
            raise SemanticsError(
                f"{origin}: {role}[{index}] is {group!r}, not a group of objects",
                expected='["TYPE", "name", ...]',
            )
        names: list[str] = []
        for item in group[1:]:
            items = [item] if isinstance(item, str) else item
            if not isinstance(items, Sequence) or not all(isinstance(n, str) for n in items):
                raise SemanticsError(
                    f"{origin}: {role}[{index}] holds {item!r}, not an object name",
                    expected="names (strings), or lists of names",
                )
            names.extend(items)
        groups.append([group[0], *names])
    return groups


def merge_groups(*lists: Sequence[Sequence[str]]) -> list[list[str]]:
    """Object groups merged by type (first-seen order), each name once."""
    merged: dict[str, list[str]] = {}
    seen: set[str] = set()
    for groups in lists:
        for group in groups:
            kind = group[0] if isinstance(group[0], str) else repr(group[0])
            bucket = merged.setdefault(kind, [])
            for name in group[1:]:
                if name.lower() not in seen:
                    seen.add(name.lower())
                    bucket.append(name)
    return [[kind, *names] for kind, names in merged.items() if names]


def _problem_objects(problem: Problem) -> list[list[Any]]:
    groups: list[list[Any]] = []
    for name, types in problem.objects.items():
        if name in problem.domain.constants:
            continue
        kind: Any = types[0] if len(types) == 1 else ["either", *types]
        groups.append([kind, problem.spell(name)])
    return groups


def _problem_init(problem: Problem) -> list[Any]:
    facts: list[Any] = [list(atom) for atom in sorted(problem.init_atoms)]
    facts += [["=", list(key), value] for key, value in sorted(problem.init_values.items())]
    return facts


def task_problem(
    domain: Domain,
    semantics: DomainSemantics,
    start_scene: SceneGraph,
    start_config: Configuration,
    *,
    goal_scene: SceneGraph | None = None,
    goal_config: Configuration | None = None,
    fact_problems: Sequence[Problem] = (),
    goal_facts: Sequence[str] = (),
    name: str = "tmkit",
) -> Problem:
    """The task problem (see the module docstring). A goal must come from somewhere: the
    goal scene, a fact file or ``goal_facts``."""
    origin = semantics.origin
    objects = object_groups(semantics.objects(start_scene), origin, "scene_objects")
    if goal_scene is not None:
        objects = merge_groups(
            objects, object_groups(semantics.objects(goal_scene), origin, "scene_objects")
        )
    file_objects = [g for p in fact_problems for g in _problem_objects(p)]
    plain = [g for g in file_objects if isinstance(g[0], str)]
    objects = merge_groups(objects, plain) + [g for g in file_objects if not isinstance(g[0], str)]
    init = semantics.scene_state(start_scene, start_config)
    try:
        problem = problem_from_facts(domain, objects, init, ["AND"], name)
    except FactError as error:
        raise SemanticsError(
            f"{origin}: scene_objects and scene_state gave invalid facts: {error.message}",
            expected=error.expected,
        ) from None
    init = init + [f for p in fact_problems for f in _problem_init(p)]
    goal: list[Any] = ["AND"]
    if goal_scene is not None:
        config = goal_config if goal_config is not None else goal_scene.variables.default()
        goal = ["AND", *semantics.goal_state(goal_scene, config)]
    try:
        problem = problem_from_facts(domain, objects, init, goal, name)
    except FactError as error:
        raise SemanticsError(
            f"{origin}: goal_state gave invalid goal facts: {error.message}",
            expected=error.expected,
        ) from None
    extra = [format_formula(p.goal, p.spell) for p in fact_problems if p.goal != Truth(True)]
    extra += list(goal_facts)
    if extra:
        problem = goal_from_text(problem, extra)
    if problem.goal == Truth(True) and goal_scene is None and not extra:
        raise SemanticsError(
            "the task has no goal",
            expected="a goal scene, a PDDL fact file with a goal, or goal facts",
        )
    return problem
