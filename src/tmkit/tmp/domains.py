"""Registered domains: what the planner node may plan for, read from a YAML file.

The file (``config/planner_domains.yaml``) maps domain names to their inputs; relative
paths are relative to the file's directory::

    domains:
      sussman:
        scene_files: [domains/sussman/sussman-start.robray]   # the robot and objects
        pddl: domains/grid-blocksworld/domain.pddl
        semantics: domains/blocks/semantics.py
        facts: []                         # PDDL fact files of every problem
        default_problem: sussman
        problems:
          sussman:
            goal_scene: [domains/sussman/sussman-goal.robray]
            # also: start_scene (files: plan from them, not the live scene),
            #       facts (PDDL fact files), goal_facts (PDDL text)
        goal_scenes: {tower: [...]}       # goal scenes a goal may name
        defaults: {max_steps: 10, motion_timeout: 3.0}   # TmpOptions fields

:func:`read_registry` checks the file (unknown keys, wrong types, options) and names
file, line and column of a mistake. :func:`tmkit.tmp.registered.load_domain` loads a
domain's files once: the node does it at start (semantics are code, loaded only from
these configured paths).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tmkit.errors import location_in_text, one_of
from tmkit.launch.errors import LaunchError
from tmkit.launch.yaml_nodes import (
    YamlDocument,
    as_scalar,
    as_str,
    as_str_list,
    fields,
    mapping_items,
    read_yaml,
)
from tmkit.tmp.errors import TmpError
from tmkit.tmp.options import ConstraintMode, TmpOptions

DOMAIN_KEYS = (
    "description",
    "scene_files",
    "pddl",
    "semantics",
    "facts",
    "problems",
    "default_problem",
    "goal_scenes",
    "defaults",
    "package_dirs",
)
PROBLEM_KEYS = ("description", "start_scene", "goal_scene", "facts", "goal_facts")
OPTION_KEYS = (
    "task_planner",
    "motion_planner",
    "max_steps",
    "motion_timeout",
    "motion_timeout_growth",
    "time_budget",
    "seed",
    "constraint",
)


@dataclass(frozen=True)
class ProblemSpec:
    """A named problem of a domain (file lists, resolved paths)."""

    name: str
    start_scene: tuple[str, ...] = ()
    goal_scene: tuple[str, ...] = ()
    facts: tuple[str, ...] = ()
    goal_facts: tuple[str, ...] = ()
    description: str = ""


@dataclass(frozen=True)
class DomainSpec:
    """A registered domain (resolved paths; ``defaults`` are :class:`TmpOptions` values)."""

    name: str
    scene_files: tuple[str, ...]
    pddl: str
    semantics: str
    facts: tuple[str, ...] = ()
    problems: Mapping[str, ProblemSpec] = field(default_factory=dict)
    default_problem: str = ""
    goal_scenes: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    defaults: Mapping[str, Any] = field(default_factory=dict)
    package_dirs: tuple[str, ...] = ()
    description: str = ""


def _paths(doc: YamlDocument, node: yaml.Node, what: str, base: Path) -> tuple[str, ...]:
    files = []
    for text, item in as_str_list(doc, node, what):
        path = Path(text) if text.startswith("package://") else (base / text)
        if not text.startswith("package://") and not _exists(path):
            raise doc.error(item, f"{what}: no such file '{text}' (looked in {base})")
        files.append(text if text.startswith("package://") else str(path))
    return tuple(files)


def _path(doc: YamlDocument, node: yaml.Node, what: str, base: Path) -> str:
    path = base / as_str(doc, node, what)
    if not _exists(path):
        raise doc.error(node, f"{what}: no such file '{node.value}' (looked in {base})")
    return str(path)


def _exists(path: Path) -> bool:
    """Whether ``path`` exists; a name the system cannot look up (too long) does not."""
    try:
        return path.exists()
    except (OSError, ValueError):
        return False


def _defaults(doc: YamlDocument, node: yaml.Node, what: str) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for key, value_node in fields(doc, node, what, OPTION_KEYS).items():
        value = as_scalar(doc, value_node, f"{what}.{key}")
        if key in ("motion_timeout", "motion_timeout_growth", "time_budget"):
            value = float(value) if isinstance(value, int) else value
        try:
            values[key] = ConstraintMode.named(str(value)) if key == "constraint" else value
            TmpOptions(**values)
        except TmpError as error:
            raise doc.error(value_node, error.message, error.expected) from None
    return values


def _texts(doc: YamlDocument, node: yaml.Node, what: str, base: Path) -> tuple[str, ...]:
    return tuple(text for text, _ in as_str_list(doc, node, what))


def _text(doc: YamlDocument, node: yaml.Node, what: str, base: Path) -> str:
    return as_str(doc, node, what, empty=True)


class _Fields:
    """The fields of one mapping, read by kind (absent ones get a default)."""

    def __init__(self, doc: YamlDocument, found: dict[str, yaml.Node], what: str, base: Path):
        self.doc, self.found, self.what, self.base = doc, found, what, base

    def get(self, key: str, read: Any, default: Any) -> Any:
        node = self.found.get(key)
        if node is None:
            return default
        return read(self.doc, node, f"{self.what}.{key}", self.base)


def _problem(doc: YamlDocument, name: str, node: yaml.Node, base: Path) -> ProblemSpec:
    what = f"problem '{name}'"
    f = _Fields(doc, fields(doc, node, what, PROBLEM_KEYS), what, base)
    return ProblemSpec(
        name=name,
        start_scene=f.get("start_scene", _paths, ()),
        goal_scene=f.get("goal_scene", _paths, ()),
        facts=f.get("facts", _paths, ()),
        goal_facts=f.get("goal_facts", _texts, ()),
        description=f.get("description", _text, ""),
    )


def _domain(doc: YamlDocument, name: str, node: yaml.Node, base: Path) -> DomainSpec:
    what = f"domain '{name}'"
    found = fields(doc, node, what, DOMAIN_KEYS, required=("scene_files", "pddl", "semantics"))
    f = _Fields(doc, found, what, base)
    problems: dict[str, ProblemSpec] = {}
    if "problems" in found:
        for key, _, value in mapping_items(doc, found["problems"], f"{what}.problems"):
            problems[key] = _problem(doc, key, value, base)
    goal_scenes: dict[str, tuple[str, ...]] = {}
    if "goal_scenes" in found:
        for key, _, value in mapping_items(doc, found["goal_scenes"], f"{what}.goal_scenes"):
            goal_scenes[key] = _paths(doc, value, f"{what}.goal_scenes.{key}", base)
    default = next(iter(problems), "")
    if "default_problem" in found:
        default = as_str(doc, found["default_problem"], f"{what}.default_problem")
        if default not in problems:
            raise doc.error(
                found["default_problem"],
                f"{what}: default_problem '{default}' is not one of its problems",
                expected=one_of(problems),
            )
    return DomainSpec(
        name=name,
        scene_files=_paths(doc, found["scene_files"], f"{what}.scene_files", base),
        pddl=_path(doc, found["pddl"], f"{what}.pddl", base),
        semantics=_path(doc, found["semantics"], f"{what}.semantics", base),
        facts=f.get("facts", _paths, ()),
        problems=problems,
        default_problem=default,
        goal_scenes=goal_scenes,
        defaults=_defaults(doc, found["defaults"], f"{what}.defaults")
        if "defaults" in found
        else {},
        package_dirs=f.get("package_dirs", _texts, ()),
        description=f.get("description", _text, ""),
    )


def read_registry(path: str | Path) -> dict[str, DomainSpec]:
    """The domains of the registry file at ``path`` (see the module docstring)."""
    file = Path(path)
    try:
        doc = read_yaml(file)
        if doc.root is None:
            raise TmpError(
                "the registry is empty",
                location=location_in_text(file, doc.text, 0),
                expected="a 'domains' mapping",
            )
        top = fields(doc, doc.root, "the registry", ("domains",), required=("domains",))
        base = file.resolve().parent
        return {
            name: _domain(doc, name, node, base)
            for name, _, node in mapping_items(doc, top["domains"], "domains")
        }
    except LaunchError as error:
        raise TmpError(error.message, location=error.location, expected=error.expected) from None
