"""Plan verification: every plan is checked before it is returned.

Three checks, each on its own code path:

1. **The task**: the action sequence is applied to the task's initial state by the task
   layer's validator (:func:`tmkit.task.validate`, an interpreter of the parsed PDDL
   that shares no code with the planners) and must reach the goal.
2. **Joint limits and continuity**: the start is within the limits; each motion starts
   where the robot is (within 1e-6 rad or m); every waypoint is within the limits.
3. **Collisions**: the motion layer's independent re-check
   (:func:`tmkit.motion.verify_segment`: forward kinematics and the scene's collision
   checker, every moved frame travelling at most 1 cm between checks; not OMPL's
   validator) of every motion segment, on the scene graph as it is at that segment.
   That graph is rebuilt here from the start scene by replaying the plan's reparents
   in order (it must have the same frames under the same parents as the graph the
   motion was planned in), with the contacts the semantics allowed for that motion (a
   grasp's finger contacts).

The report names the first failing task operator, so that the loop can forbid it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tmkit.errors import TmkitError
from tmkit.motion import CancelToken, MotionCancelledError, verify_segment
from tmkit.motion.models import ModelCache
from tmkit.motion.verify import JOIN_TOLERANCE
from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.task.model import Problem
from tmkit.task.validator import ValidationReport, validate
from tmkit.tmp.refine import RefinedStep


@dataclass(frozen=True)
class PlanVerification:
    """``ok``, or the first failing operator (``failed_step``) and why (``message``).
    ``checks``: collision checks made; ``largest_step``: the largest travel of a moved
    frame between two checks (m); ``segments``: motion segments checked."""

    ok: bool
    message: str
    task: ValidationReport
    failed_step: int | None = None
    segments: int = 0
    checks: int = 0
    largest_step: float = 0.0


def _same_tree(a: SceneGraph, b: SceneGraph) -> str | None:
    if len(a) != len(b):
        return f"{len(a)} frames instead of {len(b)}"
    for frame in b.frames():
        other = a.get(frame.name)
        if other is None:
            return f"frame '{frame.name}' is missing"
        if other.parent != frame.parent:
            return f"'{frame.name}' is under '{other.parent}', not under '{frame.parent}'"
    return None


def verify_refined(
    problem: Problem,
    start_scene: SceneGraph,
    start_config: Configuration,
    steps: Sequence[RefinedStep],
    *,
    models: ModelCache | None = None,
    cancel: CancelToken | None = None,
) -> PlanVerification:
    """Verify the refined plan ``steps`` from ``start_scene`` at ``start_config``."""
    report = validate(problem, [s.operator for s in steps])
    if not report.valid:
        failed = report.failed_step if report.failed_step is not None else len(steps) - 1
        return PlanVerification(False, f"task: {report.message()}", report, max(0, failed))
    table = start_scene.variables
    if not table.within_limits(start_config.vector, 1e-9):
        return PlanVerification(False, "the start is outside the joint limits", report, 0)
    cache = models if models is not None else ModelCache(capacity=4)
    scene, config = start_scene, start_config
    # (replayed scene, allowed pairs, the scene to check in): consecutive motions share it
    memo: tuple[SceneGraph, frozenset[tuple[str, str]], SceneGraph] | None = None
    segments = checks = 0
    largest = 0.0
    for index, step in enumerate(steps):
        for record in step.fragment.records:
            if cancel is not None and cancel.cancelled:
                raise MotionCancelledError("plan verification was cancelled")
            segment = record.segment
            if isinstance(segment, Reparent):
                try:
                    scene = scene.reparent(segment.frame, segment.new_parent, config)
                except TmkitError as error:
                    return PlanVerification(
                        False, f"{step.operator}: reparent: {error.message}", report, index
                    )
                continue
            if isinstance(segment, AllowedContacts):
                continue  # each motion is checked with the pairs of its own record
            problem_text = _check_motion(scene, config, record.scene, segment)
            if problem_text is not None:
                return PlanVerification(False, f"{step.operator}: {problem_text}", report, index)
            allowed = record.scene.allowed_collisions
            if memo is None or memo[0] is not scene or memo[1] != allowed:
                memo = (scene, allowed, scene.with_allowed_collisions(allowed))
            checked = memo[2]
            result = verify_segment(checked, config, segment, models=cache, index=segments)
            segments += 1
            checks += result.checks
            largest = max(largest, result.largest_step)
            if result.failure is not None:
                return PlanVerification(
                    False,
                    f"{step.operator}: motion re-check: {result.failure.describe()}",
                    report,
                    index,
                    segments,
                    checks,
                    largest,
                )
            config = config.with_vector_at(table.indices(segment.variables), segment.end)
    return PlanVerification(True, "verified", report, None, segments, checks, largest)


def _check_motion(
    scene: SceneGraph, config: Configuration, planned_in: SceneGraph, segment: MotionSegment
) -> str | None:
    """Why ``segment`` cannot be checked from ``scene`` at ``config`` (``None``: it can)."""
    differs = _same_tree(scene, planned_in)
    if differs is not None:
        return f"the scene replayed from the start differs from the one planned in: {differs}"
    unknown = [n for n in segment.variables if n not in scene.variables]
    if unknown:
        return f"the motion moves '{unknown[0]}', which is not a variable of the scene"
    columns = scene.variables.indices(segment.variables)
    gap = float(np.max(np.abs(config.vector[columns] - segment.start)))
    if gap > JOIN_TOLERANCE:
        return f"the motion starts {gap:.3g} away from where the robot is"
    return None
