"""Refining a task plan operator by operator through the semantics.

:class:`PlanRefiner` walks a task plan from the start scene: for operator ``k`` it looks
up the prefix cache, else calls the semantics' refinement function on the scene graph
and configuration where operator ``k - 1`` ended, then checks that the scene it ends in
is in the task state the plan expects after operator ``k`` (the semantics' scene-state
function on the refined scene must agree with the task planner on every changing
fact: a refinement that leaves a block in another cell than the operator said has not
refined it). The first operator that cannot be refined ends the walk with a
:class:`RefinementFailed`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.semantics.context import RefinementContext
from tmkit.semantics.errors import RefinementError, SemanticsError
from tmkit.semantics.fragment import Fragment
from tmkit.semantics.registry import DomainSemantics, OperatorCall
from tmkit.task.constraints import AtomLiteral, ValueLiteral, literals_from_exprs
from tmkit.task.errors import TaskError
from tmkit.task.model import Problem
from tmkit.task.plans import AbstractState, Operator, Plan
from tmkit.tmp.cache import RefinementCache, prefix_key
from tmkit.tmp.statistics import Counters


@dataclass(frozen=True)
class RefinedStep:
    """An operator and the fragment refining it (``cached``: reused from the cache)."""

    operator: Operator
    fragment: Fragment
    cached: bool = False


@dataclass(frozen=True)
class RefinementFailed:
    """Operator ``index`` could not be refined from ``scene`` at ``config``."""

    index: int
    error: RefinementError
    scene: SceneGraph
    config: Configuration
    refined: tuple[RefinedStep, ...]


def state_mismatch(
    problem: Problem, origin: str, facts: list[object], expected: AbstractState
) -> str | None:
    """How the facts of a refined scene differ from the task state ``expected`` on its
    changing facts (``None``: they agree)."""
    try:
        literals = literals_from_exprs(problem, facts, "scene_state")  # type: ignore[arg-type]
    except TaskError as error:
        raise SemanticsError(
            f"{origin}: scene_state gave invalid facts for a refined scene: {error.message}"
        ) from None
    true = {lit.atom for lit in literals if isinstance(lit, AtomLiteral) and lit.value}
    values = {
        lit.fluent: lit.value for lit in literals if isinstance(lit, ValueLiteral) and lit.equal
    }
    wrong: list[str] = []
    for atom in sorted(expected.true_atoms):
        if tuple(a.lower() for a in atom) not in true:
            wrong.append(f"({' '.join(atom)}) should hold")
    for atom in sorted(expected.false_atoms):
        if tuple(a.lower() for a in atom) in true:
            wrong.append(f"({' '.join(atom)}) should not hold")
    for key, value in sorted(expected.values.items(), key=lambda kv: kv[0]):
        got = values.get(tuple(a.lower() for a in key))
        if got != (value.lower() if value is not None else None):
            name = f"({' '.join(key)})"
            wrong.append(f"{name} should be {value or 'undefined'}, is {got or 'undefined'}")
    return "; ".join(wrong[:4]) + (" ..." if len(wrong) > 4 else "") if wrong else None


class PlanRefiner:
    """Refines task plans from one start (see the module docstring). One per run."""

    def __init__(
        self,
        problem: Problem,
        semantics: DomainSemantics,
        start_scene: SceneGraph,
        start_config: Configuration,
        context: RefinementContext,
        cache: RefinementCache | None,
        counters: Counters,
        before_operator: Callable[[Operator, int], None],
    ) -> None:
        self.problem = problem
        self.semantics = semantics
        self.start_scene = start_scene
        self.start_config = start_config
        self.context = context
        self.cache = cache
        self.counters = counters
        self.before_operator = before_operator
        self._attempts: dict[tuple[tuple[str, ...], ...], int] = {}

    def refine(self, plan: Plan) -> tuple[RefinedStep, ...] | RefinementFailed:
        scene, config = self.start_scene, self.start_config
        done: list[RefinedStep] = []
        for index, step in enumerate(plan.steps):
            key = prefix_key(plan.operators[: index + 1])
            cached = self.cache.get(key) if self.cache is not None else None
            if cached is not None:
                self.counters.cache_hits += 1
                done.append(RefinedStep(step.operator, cached, cached=True))
                scene, config = cached.final_scene, cached.final_config
                continue
            self.before_operator(step.operator, index)
            expected = plan.steps[index + 1].state if index + 1 < len(plan) else plan.final_state
            outcome = self._refine_one(key, step.operator, scene, config, expected)
            if isinstance(outcome, RefinementError):
                self.counters.refinements_failed += 1
                return RefinementFailed(index, outcome, scene, config, tuple(done))
            if self.cache is not None:
                self.cache.put(key, outcome)
            done.append(RefinedStep(step.operator, outcome))
            scene, config = outcome.final_scene, outcome.final_config
        return tuple(done)

    def _refine_one(
        self,
        key: tuple[tuple[str, ...], ...],
        operator: Operator,
        scene: SceneGraph,
        config: Configuration,
        expected: AbstractState,
    ) -> Fragment | RefinementError:
        attempt = self._attempts.get(key, 0)
        self._attempts[key] = attempt + 1
        self.context.begin_attempt("/".join(" ".join(k) for k in key) + f"#{attempt}")
        self.counters.refinements_tried += 1
        began = time.monotonic()
        try:
            fragment = self.semantics.refine(
                scene, config, OperatorCall(operator.name, operator.args, self.context)
            )
        except RefinementError as error:
            return error
        finally:
            self.counters.motion_time += time.monotonic() - began
        facts = self.semantics.scene_state(fragment.final_scene, fragment.final_config)
        wrong = state_mismatch(self.problem, self.semantics.origin, facts, expected)
        if wrong is not None:
            return RefinementError(
                f"the refinement of {operator} ends in another task state than the plan's: {wrong}"
            )
        return fragment
