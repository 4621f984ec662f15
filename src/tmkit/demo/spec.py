"""Demo descriptions: ``config/demos/NAME.yaml``.

A demo names the graph file to launch, inline parameters for its nodes (``{out}`` in a
string value is replaced by the demo's output directory), the stages to run in order,
and the planning request (domain, problem) for the stages that plan. Example::

    description: Set the table
    graph: ../graphs/default.yaml
    parameters:
      recorder: {output: "{out}/recording.mcap"}
    stages: [scene, plan, execute, render]
    plan: {domain: table_setting, problem: default}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from tmkit.errors import TmkitError, one_of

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
            if isinstance(value, list):
                return [fill(v) for v in value]
            return value

        return {
            node: {k: fill(v) for k, v in params.items()}
            for node, params in self.parameters.items()
        }


def available_demos(directory: Path) -> list[str]:
    return sorted(p.stem for p in directory.glob("*.yaml"))


def _expect(condition: bool, path: Path, what: str, expected: str) -> None:
    if not condition:
        raise DemoError(f"{path}: {what}", expected=expected)


def read_demo(directory: Path, name: str) -> DemoSpec:
    """The demo ``name`` from ``directory/NAME.yaml``."""
    path = directory / f"{name}.yaml"
    if not path.is_file():
        raise DemoError(
            f"there is no demo named '{name}'", expected=one_of(available_demos(directory))
        )
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise DemoError(f"{path}: cannot read the demo description: {error}") from None
    _expect(isinstance(data, dict), path, "the file holds no mapping", "keys " + ", ".join(_KEYS))
    unknown = set(data) - set(_KEYS)
    _expect(
        not unknown, path, f"unknown key(s): {', '.join(sorted(map(str, unknown)))}", one_of(_KEYS)
    )
    stages = data.get("stages", [])
    _expect(
        isinstance(stages, list) and all(s in STAGES for s in stages),
        path,
        f"'stages' must list stage names, got {stages!r}",
        "a list of " + one_of(STAGES),
    )
    graph = data.get("graph")
    _expect(
        isinstance(graph, str),
        path,
        "'graph' must name a graph file",
        "a path relative to the demo",
    )
    parameters = data.get("parameters", {}) or {}
    _expect(
        isinstance(parameters, dict) and all(isinstance(v, dict) for v in parameters.values()),
        path,
        "'parameters' must map node names to parameter mappings",
        "{node: {name: value}}",
    )
    plan = None
    if "plan" in data:
        request = data["plan"]
        _expect(
            isinstance(request, dict) and isinstance(request.get("domain"), str),
            path,
            "'plan' must give at least a domain",
            "{domain: NAME, problem: NAME}",
        )
        extra = set(request) - set(_PLAN_KEYS)
        _expect(
            not extra, path, f"unknown plan key(s): {', '.join(sorted(extra))}", one_of(_PLAN_KEYS)
        )
        plan = PlanRequest(
            domain=request["domain"],
            problem=str(request.get("problem", "")),
            goal_scene=str(request.get("goal_scene", "")),
            timeout=_positive(request, "timeout", 600.0, path),
        )
    _expect(
        plan is not None or not {"plan", "execute"} & set(stages),
        path,
        "the stages plan/execute need a 'plan' request",
        "a 'plan: {domain: ...}' entry",
    )
    return DemoSpec(
        name=name,
        path=path,
        description=str(data.get("description", name)),
        graph=(path.parent / graph).resolve(),
        stages=tuple(stages),
        parameters={str(k): dict(v) for k, v in parameters.items()},
        plan=plan,
        up_timeout=_positive(data, "up_timeout", 120.0, path),
        placement_tolerance=_positive(data, "placement_tolerance", 0.01, path),
    )


def _positive(data: dict[str, Any], key: str, default: float, path: Path) -> float:
    value = data.get(key, default)
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    _expect(
        ok and math.isfinite(value) and value > 0, path, f"'{key}' is {value!r}", "a number above 0"
    )
    return float(value)
