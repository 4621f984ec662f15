"""Registered domains with their files loaded, and the planning problem of a request.

:func:`load_domain` loads a :class:`~tmkit.tmp.domains.DomainSpec`'s files once (the
planner node does it when it starts); :meth:`LoadedDomain.problem` turns a request (a
problem name, a goal scene name, goal facts, the live start scene and configuration)
into a :class:`~tmkit.tmp.problem.TmpProblem`, raising :class:`~tmkit.tmp.errors.TmpError`
for names that are not registered.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from tmkit.errors import one_of
from tmkit.plan.model import PlanHeader
from tmkit.scene.compose import load_scene
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.scene.meshes import MeshCache
from tmkit.semantics.loader import load_semantics
from tmkit.semantics.registry import DomainSemantics
from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.model import Domain, Problem
from tmkit.task.problem_parser import parse_problem_file
from tmkit.tmp.domains import DomainSpec, ProblemSpec
from tmkit.tmp.errors import TmpError
from tmkit.tmp.options import TmpOptions
from tmkit.tmp.problem import TmpProblem


@dataclass(frozen=True)
class LoadedDomain:
    """A domain with its files loaded: the PDDL domain, the semantics, the scene (with
    meshes: it is the geometry planning uses), the fact files and every goal scene."""

    spec: DomainSpec
    domain: Domain
    semantics: DomainSemantics
    scene: SceneGraph
    facts: tuple[Problem, ...]
    scenes: Mapping[tuple[str, ...], SceneGraph]

    def problem_names(self) -> tuple[str, ...]:
        return tuple(self.spec.problems)

    def options(self, base: TmpOptions) -> TmpOptions:
        """``base`` with the domain's defaults."""
        return base.with_(**self.spec.defaults) if self.spec.defaults else base

    def problem(
        self,
        problem: str = "",
        *,
        goal_scene: str = "",
        goal_facts: Sequence[str] = (),
        start_scene: SceneGraph | None = None,
        start_config: Configuration | None = None,
        revision: int = 0,
    ) -> TmpProblem:
        """The planning problem of a request: the named problem (default: the domain's),
        its goal scene or the registered goal scene named, extra goal facts, from
        ``start_scene`` (the live scene; default: the problem's or the domain's scene) at
        ``start_config`` (default: that scene's defaults)."""
        spec = self.spec
        name = problem or spec.default_problem
        chosen = spec.problems.get(name) if name else ProblemSpec("")
        if chosen is None:
            raise TmpError(
                f"domain '{spec.name}' has no problem '{name}'", expected=one_of(spec.problems)
            )
        goal_files = chosen.goal_scene
        if goal_scene:
            if goal_scene not in spec.goal_scenes:
                raise TmpError(
                    f"domain '{spec.name}' has no goal scene '{goal_scene}'",
                    expected=one_of(spec.goal_scenes),
                )
            goal_files = spec.goal_scenes[goal_scene]
        if start_scene is None:
            start_scene = self.scenes[chosen.start_scene] if chosen.start_scene else self.scene
        config = start_config if start_config is not None else start_scene.variables.default()
        problem_facts = tuple(parse_problem_file(f, self.domain) for f in chosen.facts)
        start_files = chosen.start_scene or (f"scene revision {revision}",)
        return TmpProblem(
            domain=self.domain,
            semantics=self.semantics,
            start_scene=start_scene,
            start_config=config,
            goal_scene=self.scenes[goal_files] if goal_files else None,
            fact_problems=self.facts + problem_facts,
            goal_facts=chosen.goal_facts + tuple(goal_facts),
            header=PlanHeader(
                semantics=(spec.semantics,),
                task_domain=(spec.pddl, *spec.facts, *chosen.facts),
                start_scene=start_files,
                goal_scene=goal_files,
            ),
            name=f"{spec.name}-{name}" if name else spec.name,
        )


def load_domain(spec: DomainSpec, mesh_cache: MeshCache | None = None) -> LoadedDomain:
    """Load every file of ``spec`` (errors name the file, line and column); a
    ``mesh_cache`` shared by the domains of a registry reads each mesh once."""
    dirs = spec.package_dirs
    meshes = mesh_cache if mesh_cache is not None else MeshCache()
    scene = load_scene(spec.scene_files, package_dirs=dirs, mesh_cache=meshes)
    scenes: dict[tuple[str, ...], SceneGraph] = {}
    for problem in spec.problems.values():
        if problem.start_scene and problem.start_scene not in scenes:
            scenes[problem.start_scene] = (
                scene
                if tuple(problem.start_scene) == tuple(spec.scene_files)
                else load_scene(problem.start_scene, package_dirs=dirs, mesh_cache=meshes)
            )
        if problem.goal_scene and problem.goal_scene not in scenes:
            scenes[problem.goal_scene] = load_scene(
                problem.goal_scene, package_dirs=dirs, load_meshes=False
            )
    for files in spec.goal_scenes.values():
        if files not in scenes:
            scenes[files] = load_scene(files, package_dirs=dirs, load_meshes=False)
    domain = parse_domain_file(spec.pddl)
    return LoadedDomain(
        spec=spec,
        domain=domain,
        semantics=load_semantics(spec.semantics),
        scene=scene,
        facts=tuple(parse_problem_file(f, domain) for f in spec.facts),
        scenes=scenes,
    )
