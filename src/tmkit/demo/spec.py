"""Demo descriptions: ``config/demos/NAME.yaml``.

A demo names the graph file to launch, inline parameters for its nodes (``{out}`` in a
string value is replaced by the demo's output directory), the stages to run in order,
and the planning request (domain, problem) for the stages that plan. Inline parameters
follow the graph file's rules (nested mappings become dotted names, lists become
arrays of one type). Errors name file, line and column. Example::

    description: Set the table
    graph: ../graphs/default.yaml
    parameters:
      recorder: {output: "{out}/recording.mcap"}
    stages: [scene, plan, execute, render]
    plan: {domain: table_setting, problem: default}
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tmkit.errors import TmkitError, location_in_text, one_of
from tmkit.launch.errors import LaunchError
from tmkit.launch.params import inline_parameters
from tmkit.launch.yaml_nodes import (
    YamlDocument,
    as_scalar,
    as_str,
    as_str_list,
    fields,
    mapping_items,
    read_yaml,
)

#: Every stage a demo may list, in the order they make sense.
STAGES = ("scene", "plan", "execute", "render")
_KEYS = (
    "description",
    "graph",
    "parameters",
    "stages",
    "plan",
    "up_timeout",
    "placement_tolerance",
)
_PLAN_KEYS = ("domain", "problem", "goal_scene", "timeout")


class DemoError(TmkitError):
    """A demo that does not exist or whose description is malformed."""


@dataclass(frozen=True)
class PlanRequest:
    domain: str
    problem: str = ""
    goal_scene: str = ""
    timeout: float = 600.0  # s for the plan action


@dataclass(frozen=True)
class DemoSpec:
    name: str
    path: Path
    description: str
    graph: Path
    stages: tuple[str, ...]
    parameters: dict[str, dict[str, Any]] = field(default_factory=dict)
    plan: PlanRequest | None = None
    up_timeout: float = 120.0  # s for the whole graph to come up
    placement_tolerance: float = 0.01  # m an executed object may end from its planned pose

    def node_parameters(self, out: Path) -> dict[str, dict[str, Any]]:
        """The inline parameters with ``{out}`` replaced by ``out``."""

        def fill(value: Any) -> Any:
            if isinstance(value, str):
                return value.replace("{out}", str(out))
            if isinstance(value, tuple | list):
                return tuple(fill(v) for v in value)
            return value

        return {
            node: {k: fill(v) for k, v in params.items()}
            for node, params in self.parameters.items()
        }


def available_demos(directory: Path) -> list[str]:
    return sorted(p.stem for p in directory.glob("*.yaml"))


def read_demo(directory: Path, name: str) -> DemoSpec:
    """The demo ``name`` from ``directory/NAME.yaml``; a :class:`DemoError` naming file,
    line and column for a malformed description."""
    path = directory / f"{name}.yaml"
    if not path.is_file():
        raise DemoError(
            f"there is no demo named '{name}'", expected=one_of(available_demos(directory))
        )
    try:
        return _demo(read_yaml(path), name)
    except LaunchError as error:
        raise DemoError(error.message, location=error.location, expected=error.expected) from None


def _demo(doc: YamlDocument, name: str) -> DemoSpec:
    if doc.root is None:
        raise LaunchError(
            "the demo description is empty",
            location=location_in_text(doc.path, doc.text, 0),
            expected="a mapping with keys " + ", ".join(_KEYS),
        )
    f = fields(doc, doc.root, "the demo description", _KEYS)
    stages: list[str] = []
    for stage, node in as_str_list(doc, f["stages"], "'stages'") if "stages" in f else []:
        if stage not in STAGES:
            raise doc.error(node, f"unknown stage '{stage}'", expected=one_of(STAGES))
        stages.append(stage)
    if "graph" not in f:
        raise doc.error(doc.root, "'graph' must name a graph file", "a path relative to the demo")
    graph = as_str(doc, f["graph"], "'graph'")
    parameters: dict[str, dict[str, Any]] = {}
    if "parameters" in f and not _is_null(f["parameters"]):
        for node_name, _, value in mapping_items(doc, f["parameters"], "'parameters'"):
            parameters[node_name] = dict(inline_parameters(doc, value))
    plan = _plan(doc, f["plan"]) if "plan" in f else None
    if plan is None and {"plan", "execute"} & set(stages):
        raise doc.error(
            f["stages"],
            "the stages plan/execute need a 'plan' request",
            "a 'plan: {domain: ...}' entry",
        )
    return DemoSpec(
        name=name,
        path=doc.path,
        description=as_str(doc, f["description"], "'description'") if "description" in f else name,
        graph=(doc.path.parent / graph).resolve(),
        stages=tuple(stages),
        parameters=parameters,
        plan=plan,
        up_timeout=_positive(doc, f, "up_timeout", 120.0),
        placement_tolerance=_positive(doc, f, "placement_tolerance", 0.01),
    )


def _plan(doc: YamlDocument, node: yaml.Node) -> PlanRequest:
    f = fields(doc, node, "'plan'", _PLAN_KEYS, required=("domain",))

    def text(key: str) -> str:
        return str(as_scalar(doc, f[key], f"'{key}'")) if key in f else ""

    return PlanRequest(
        domain=as_str(doc, f["domain"], "'domain'"),
        problem=text("problem"),
        goal_scene=text("goal_scene"),
        timeout=_positive(doc, f, "timeout", 600.0),
    )


def _is_null(node: yaml.Node) -> bool:
    return isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null"


def _positive(doc: YamlDocument, f: dict[str, yaml.Node], key: str, default: float) -> float:
    if key not in f:
        return default
    value = as_scalar(doc, f[key], f"'{key}'")
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise doc.error(f[key], f"'{key}' is {f[key].value!r}", expected="a number above 0")
    return float(value)
