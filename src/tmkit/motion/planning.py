"""One joint-space planning problem through OMPL: start, goal states, validity, a
planner by name, simplification and re-validation.

:func:`plan_path` builds a ``SimpleSetup`` over the chain's space (see
:mod:`~tmkit.motion.space`) with

- the chain's :class:`~tmkit.motion.validity.ChainValidity` as state validity checker;
- OMPL's discrete motion validator at the settings' ``resolution`` (rad, Euclidean);
- the goal as OMPL ``GoalStates``, filled up front with the goal configurations (IK
  solutions, computed before planning so that the search is reproducible);
- a timed termination condition for the time left, registered with the cancel token
  (``terminate()`` on cancel);

then runs the planner, accepts only an exact solution, shortens it with OMPL's
``PathSimplifier`` (:func:`_shorten`) and re-checks the shortened path (every state and
every motion at the same resolution, and its ends); if that check fails, the path as
planned is kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.motion.cancel import Budget
from tmkit.motion.errors import MotionPlanningError
from tmkit.motion.planners.registry import THREADED, make_planner
from tmkit.motion.settings import MotionSettings
from tmkit.motion.space import make_space, path_values, resolution_fraction, seed_ompl, to_state
from tmkit.motion.validity import ChainValidity

FloatArray = npt.NDArray[np.float64]

#: Ends of a path within this (rad) of the start or a goal state count as those states.
END_TOLERANCE = 1e-6
#: Rounds of shortcutting at most (see :func:`_shorten`).
SIMPLIFY_ROUNDS = 5


@dataclass(frozen=True, eq=False)
class JointPath:
    """A collision-free polyline in joint space (one row per waypoint) and how it was
    found: waypoints before simplification, time planning and simplifying (s)."""

    waypoints: FloatArray
    raw_waypoints: int
    planning_time: float
    simplify_time: float
    simplified: bool


def _ptc(seconds: float) -> Any:
    from ompl import base as ob

    return ob.timedPlannerTerminationCondition(max(0.0, seconds))


def _ends_match(path: FloatArray, start: FloatArray, goals: Sequence[FloatArray]) -> bool:
    if float(np.max(np.abs(path[0] - start))) > END_TOLERANCE:
        return False
    return any(float(np.max(np.abs(path[-1] - goal))) <= END_TOLERANCE for goal in goals)


def plan_path(
    validity: ChainValidity,
    names: Sequence[str],
    bounds: tuple[FloatArray, FloatArray],
    start: npt.ArrayLike,
    goals: Sequence[FloatArray],
    settings: MotionSettings,
    budget: Budget,
) -> JointPath:
    """A path from ``start`` to one of ``goals`` (chain values, all valid), or a
    :class:`MotionPlanningError` (no exact solution in the time left; carrying the
    colliding frames seen), or ``MotionCancelledError``."""
    from ompl import base as ob
    from ompl import geometric as og

    k = len(names)
    q_start = np.asarray(start, dtype=np.float64)
    if settings.planner in THREADED:
        # PRM adds goal states after the first from its second thread, which would then
        # call the Python validity checker while holding its graph lock, waiting for the
        # GIL that the solving thread holds while it waits for that lock: give it one.
        goals = goals[:1]
    seed_ompl(settings.seed)
    space = make_space(names, *bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(validity.ompl_checker())
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(resolution_fraction(space, settings.resolution))
    goal = ob.GoalStates(si)
    for q in goals:
        goal.addState(to_state(space, q))
    setup.setStartState(to_state(space, q_start))
    setup.setGoal(goal)
    objective = ob.PathLengthOptimizationObjective(si)
    if not settings.optimize:
        objective.setCostThreshold(ob.Cost(math.inf))  # the first solution is good enough
    setup.setOptimizationObjective(objective)
    setup.setPlanner(make_planner(settings.planner, si, settings.planner_range))
    setup.setup()
    began = time.monotonic()
    ptc = _ptc(budget.remaining())
    with budget.token.on_cancel(ptc.terminate):
        setup.solve(ptc)
    planning_time = time.monotonic() - began
    budget.check()
    if not setup.haveExactSolutionPath():
        raise MotionPlanningError(
            f"{settings.planner} found no motion to the goal in {planning_time:.2f} s "
            f"({len(goals)} goal configuration{'s' if len(goals) != 1 else ''})",
            colliding_frames=validity.log.pairs(),
        )
    path = og.PathGeometric(setup.getSolutionPath())
    raw = path_values(path, k)
    if not _ends_match(raw, q_start, goals):
        raise MotionPlanningError(
            f"{settings.planner} returned a path that does not join the start and a goal",
            colliding_frames=validity.log.pairs(),
        )
    waypoints, simplified, simplify_time = raw, False, 0.0
    if settings.simplify and len(raw) > 2 and not budget.expired():
        began = time.monotonic()
        _shorten(og.PathSimplifier(si, goal), path, began + settings.simplify_time, budget)
        candidate = path_values(path, k)
        if path.check() and _ends_match(candidate, q_start, goals):
            waypoints, simplified = candidate, True
        simplify_time = time.monotonic() - began
    return JointPath(waypoints, len(raw), planning_time, simplify_time, simplified)


def _shorten(simplifier: Any, path: Any, until: float, budget: Budget) -> None:
    """Shorten ``path`` in place with OMPL's PathSimplifier: rounds of random vertex
    shortcuts (``reduceVertices``), partial shortcuts (``partialShortcutPath``) and
    merging of close vertices, until a round changes nothing, :data:`SIMPLIFY_ROUNDS`
    rounds were made, or ``until`` (monotonic s) passes. No B-spline smoothing: it adds
    waypoints, and each waypoint is a stop of the rest-to-rest time parametrization.
    The cancel token is checked between calls (each takes a few tens of ms at most)."""
    for _ in range(SIMPLIFY_ROUNDS):
        changed = False
        for step in (
            simplifier.reduceVertices,
            simplifier.partialShortcutPath,
            simplifier.collapseCloseVertices,
        ):
            budget.check()
            if time.monotonic() >= until or budget.expired():
                return
            changed = bool(step(path)) or changed
        if not changed:
            return
