"""The inputs of a task–motion planning run, as one value.

A :class:`TmpProblem` holds everything parsed and loaded: the PDDL domain, the domain
semantics, the start scene graph and configuration, and the goal (a goal scene, PDDL
fact files, goal facts in PDDL text, or several of these). ``header`` names the input
files for the plan file's header comments. :mod:`tmkit.tmp.inputs` builds one from
files given as the original TMKit took them; the planner node builds one from its
registered domains and the scene node's scene.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tmkit.plan.model import PlanHeader
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.semantics.registry import DomainSemantics
from tmkit.task.model import Domain, Problem


@dataclass(frozen=True)
class TmpProblem:
    """Inputs of one planning run (see the module docstring)."""

    domain: Domain
    semantics: DomainSemantics
    start_scene: SceneGraph
    start_config: Configuration
    goal_scene: SceneGraph | None = None
    goal_config: Configuration | None = None
    fact_problems: tuple[Problem, ...] = ()
    goal_facts: tuple[str, ...] = ()
    header: PlanHeader = field(default_factory=PlanHeader)
    name: str = "tmkit"
