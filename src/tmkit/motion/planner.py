"""The motion layer's public API: plan a chain's motion to a pose, to a configuration,
or along a straight line, and solve inverse kinematics.

A :class:`MotionPlanner` holds the :class:`~tmkit.motion.models.ModelCache` (per-graph
Pinocchio and coal models), so planning on many graphs that differ by one reparent stays
cheap. It is not thread-safe: one per thread. Every call takes

- ``scene`` (a :class:`~tmkit.scene.graph.SceneGraph`) and ``config`` (its full
  :class:`~tmkit.scene.config.Configuration`: the start, and where every variable not in
  the chain stays);
- the chain to move: ``root`` (above the joints) and ``tip`` (the frame placed at the
  goal, e.g. ``end_effector_grasp``);
- optional ``settings`` (else the planner's) and a ``cancel`` token.

It returns a :class:`~tmkit.motion.result.MotionResult` whose segment is timed and, unless
the settings say otherwise, verified independently (:mod:`~tmkit.motion.verify`). It
raises :class:`~tmkit.motion.errors.MotionPlanningError` when no motion is found (with the
colliding frames seen), :class:`~tmkit.motion.errors.MotionCancelledError` when cancelled, and
:class:`~tmkit.motion.errors.MotionError` for bad input.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.motion import ik
from tmkit.motion.cancel import Budget, CancelToken
from tmkit.motion.cartesian import cartesian_path
from tmkit.motion.errors import MotionError, MotionPlanningError
from tmkit.motion.goals import PoseGoal, pose_goal
from tmkit.motion.models import ModelCache
from tmkit.motion.planning import JointPath, plan_path
from tmkit.motion.result import MotionResult, MotionStatistics, path_length, timed_segment
from tmkit.motion.settings import MotionSettings
from tmkit.motion.space import planning_bounds
from tmkit.motion.validity import ChainValidity
from tmkit.motion.verify import verify_segment
from tmkit.scene.chain import Chain
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]
JointGoal = Mapping[str, float] | Configuration | npt.ArrayLike


@dataclass(frozen=True)
class _Request:
    scene: SceneGraph
    config: Configuration
    chain: Chain
    validity: ChainValidity
    bounds: tuple[FloatArray, FloatArray]
    start: FloatArray
    settings: MotionSettings
    budget: Budget


class MotionPlanner:
    """Plans motions of chains in scene graphs (see the module docstring)."""

    def __init__(self, settings: MotionSettings | None = None, *, cache_size: int = 16) -> None:
        self.settings = settings if settings is not None else MotionSettings()
        self.models = ModelCache(cache_size)

    # ------------------------------------------------------------------ requests
    def plan_to_pose(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        goal: PoseGoal | npt.ArrayLike,
        *,
        settings: MotionSettings | None = None,
        cancel: CancelToken | None = None,
    ) -> MotionResult:
        """A motion bringing ``tip`` to ``goal`` (a :class:`PoseGoal`, or a 4×4
        ``T_world_tip`` with full orientation and default tolerances). Goal states are
        collision-free IK solutions gathered before planning."""
        request = self._request(scene, config, root, tip, settings, cancel)
        target = pose_goal(goal)
        began = time.monotonic()
        if target.satisfied_by(request.chain.fk(request.start)):
            return self._finish(request, np.array([request.start]), ik_time=0.0)
        solutions = self._ik(request, target, request.settings.ik_solutions)
        ik_time = time.monotonic() - began
        path = plan_path(
            request.validity,
            request.chain.variables,
            request.bounds,
            request.start,
            solutions,
            request.settings,
            request.budget,
        )
        return self._finish(
            request, path.waypoints, ik_time=ik_time, path=path, goal_states=len(solutions)
        )

    def plan_to_configuration(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        goal: JointGoal,
        *,
        settings: MotionSettings | None = None,
        cancel: CancelToken | None = None,
    ) -> MotionResult:
        """A motion of the chain to joint values ``goal``: a mapping variable → value
        (chain variables not named keep their start value), a full configuration of the
        scene (its chain values are used), or an array in the chain's variable order."""
        request = self._request(scene, config, root, tip, settings, cancel)
        q_goal = self._joint_goal(request, goal)
        if float(np.max(np.abs(q_goal - request.start))) <= 1e-12:
            return self._finish(request, np.array([request.start]), ik_time=0.0)
        outside = [
            name
            for name, value, low, high in zip(
                request.chain.variables, q_goal, *request.bounds, strict=True
            )
            if not low <= value <= high
        ]
        if outside:
            raise MotionPlanningError(
                f"the goal configuration is outside the joint limits of {', '.join(outside)}"
            )
        if not request.validity.is_valid(q_goal, examine=True):
            pairs = request.validity.colliding_pairs(q_goal)
            raise MotionPlanningError(
                "the goal configuration is in collision: " + _pairs_text(pairs),
                colliding_frames=pairs,
            )
        path = plan_path(
            request.validity,
            request.chain.variables,
            request.bounds,
            request.start,
            [q_goal],
            request.settings,
            request.budget,
        )
        return self._finish(request, path.waypoints, ik_time=0.0, path=path, goal_states=1)

    def plan_cartesian(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        T_world_target: npt.ArrayLike,
        *,
        settings: MotionSettings | None = None,
        cancel: CancelToken | None = None,
    ) -> MotionResult:
        """A motion moving ``tip`` along the straight line from its pose at ``config`` to
        ``T_world_target`` (4×4; the orientation turns uniformly about one axis); see
        :mod:`~tmkit.motion.cartesian`."""
        request = self._request(scene, config, root, tip, settings, cancel)
        target = PoseGoal(np.asarray(T_world_target, dtype=np.float64))
        began = time.monotonic()
        waypoints = cartesian_path(
            request.chain,
            request.validity,
            request.bounds,
            request.start,
            target.T_world_tip,
            request.settings,
            request.budget,
        )
        return self._finish(request, waypoints, ik_time=time.monotonic() - began)

    def translate(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        offset_world: npt.ArrayLike,
        *,
        settings: MotionSettings | None = None,
        cancel: CancelToken | None = None,
    ) -> MotionResult:
        """A straight-line motion of ``tip`` by ``offset_world`` (m, world axes), keeping
        its orientation (e.g. a lift: ``(0, 0, 0.1)``)."""
        offset = np.asarray(offset_world, dtype=np.float64)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise MotionError(
                f"a Cartesian offset needs three finite values, got {offset.tolist()}",
                expected="(dx, dy, dz) in m, world axes",
            )
        chain = self._chain(scene, config, root, tip)
        T = np.array(chain.fk(config.vector[chain.indices]))
        T[:3, 3] += offset
        return self.plan_cartesian(scene, config, root, tip, T, settings=settings, cancel=cancel)

    def solve_ik(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        goal: PoseGoal | npt.ArrayLike,
        *,
        count: int = 1,
        settings: MotionSettings | None = None,
        cancel: CancelToken | None = None,
    ) -> tuple[Configuration, ...]:
        """Up to ``count`` distinct collision-free configurations placing ``tip`` at
        ``goal`` (the first nearest the start, usually); a :class:`MotionPlanningError`
        when there is none."""
        request = self._request(scene, config, root, tip, settings, cancel)
        solutions = self._ik(request, pose_goal(goal), count)
        indices = request.chain.indices
        return tuple(config.with_vector_at(indices, q) for q in solutions)

    # ------------------------------------------------------------------ parts
    def _chain(self, scene: SceneGraph, config: Configuration, root: str, tip: str) -> Chain:
        return self.models.chain(scene, root, tip, config)

    def _request(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        settings: MotionSettings | None,
        cancel: CancelToken | None,
    ) -> _Request:
        chosen = settings if settings is not None else self.settings
        budget = Budget(chosen.timeout, cancel)
        budget.check()
        if not np.all(np.isfinite(config.vector)):
            raise MotionError("the start configuration holds a value that is not finite")
        chain = self._chain(scene, config, root, tip)
        checker = self.models.models(scene).checker
        validity = ChainValidity(checker, chain)
        start = np.array(config.vector[chain.indices], dtype=np.float64)
        bounds = planning_bounds(scene, chain)
        outside = [
            f"{name} = {value:.6g} (limits [{low:.6g}, {high:.6g}])"
            for name, value, low, high in zip(chain.variables, start, *bounds, strict=True)
            if not low - 1e-9 <= value <= high + 1e-9
        ]
        if outside:
            raise MotionPlanningError(
                "the start is outside the joint limits: " + "; ".join(outside)
            )
        start = np.clip(start, *bounds)
        if not validity.is_valid(start, examine=True):
            pairs = validity.colliding_pairs(start)
            raise MotionPlanningError(
                "the start configuration is in collision: " + _pairs_text(pairs),
                colliding_frames=pairs,
            )
        return _Request(scene, config, chain, validity, bounds, start, chosen, budget)

    def _ik(self, request: _Request, goal: PoseGoal, wanted: int) -> list[FloatArray]:
        settings = request.settings
        found = ik.solve(
            request.chain,
            goal,
            request.start,
            request.bounds,
            np.random.default_rng(settings.seed),
            restarts=settings.ik_restarts,
            wanted=wanted,
            accept=lambda q: request.validity.is_valid(q, examine=True),
            budget=request.budget,
        )
        if not found.solutions:
            if found.converged:
                why = f"all {found.converged} solutions found collide"
            else:
                why = "no descent reached the pose (out of reach?)"
            raise MotionPlanningError(
                f"no collision-free inverse kinematics solution for '{request.chain.tip}' "
                f"after {found.descents} descents: {why}",
                colliding_frames=request.validity.log.pairs(),
            )
        return list(found.solutions)

    def _joint_goal(self, request: _Request, goal: JointGoal) -> FloatArray:
        chain = request.chain
        if isinstance(goal, Configuration):
            if goal.table != request.scene.variables:
                raise MotionError("the goal configuration is not one of this scene's")
            values = np.array(goal.vector[chain.indices], dtype=np.float64)
        elif isinstance(goal, Mapping):
            values = request.start.copy()
            position = {name: i for i, name in enumerate(chain.variables)}
            for name, value in goal.items():
                if name not in position:
                    raise MotionError(
                        f"'{name}' is not a variable of the chain '{chain.root}' → '{chain.tip}'",
                        expected=one_of(chain.variables),
                    )
                values[position[name]] = float(value)
        else:
            values = np.array(goal, dtype=np.float64).reshape(-1)
            if values.shape != (len(chain.variables),):
                raise MotionError(
                    f"a joint goal of this chain has {len(chain.variables)} values, "
                    f"not {values.size}",
                    expected=f"values for: {', '.join(chain.variables)}",
                )
        if not np.all(np.isfinite(values)):
            raise MotionError("the goal configuration holds a value that is not finite")
        return values

    def _finish(
        self,
        request: _Request,
        waypoints: FloatArray,
        *,
        ik_time: float,
        path: JointPath | None = None,
        goal_states: int = 0,
    ) -> MotionResult:
        settings, chain = request.settings, request.chain
        segment = timed_segment(request.scene.variables, chain.variables, waypoints, settings)
        verify_time = 0.0
        if settings.verify and len(segment.waypoints) > 1:
            began = time.monotonic()
            report = verify_segment(request.scene, request.config, segment, models=self.models)
            verify_time = time.monotonic() - began
            if report.failure is not None:
                raise MotionPlanningError(
                    "the motion found failed the independent 1 cm re-check: "
                    + report.failure.describe(),
                    colliding_frames=report.failure.colliding_frames,
                )
        stats = MotionStatistics(
            planner=settings.planner,
            total_time=request.budget.elapsed(),
            ik_time=ik_time,
            verify_time=verify_time,
            goal_states=goal_states,
            validity_checks=request.validity.checks,
            waypoints=len(segment.waypoints),
            raw_waypoints=len(segment.waypoints),
            path_length=path_length(segment.waypoints),
        )
        if path is not None:
            stats = replace(
                stats,
                planning_time=path.planning_time,
                simplify_time=path.simplify_time,
                raw_waypoints=path.raw_waypoints,
            )
        final = request.config.with_vector_at(chain.indices, segment.end)
        return MotionResult(segment, final, stats)


def _pairs_text(pairs: tuple[tuple[str, str], ...]) -> str:
    shown = ", ".join(f"{a}–{b}" for a, b in pairs[:6])
    return shown + (f" (and {len(pairs) - 6} more)" if len(pairs) > 6 else "")


def plan_to_pose(
    scene: SceneGraph,
    config: Configuration,
    root: str,
    tip: str,
    goal: PoseGoal | npt.ArrayLike,
    settings: MotionSettings | None = None,
    *,
    cancel: CancelToken | None = None,
) -> MotionResult:
    """:meth:`MotionPlanner.plan_to_pose` with a planner of its own (no cache kept)."""
    return MotionPlanner(settings, cache_size=1).plan_to_pose(
        scene, config, root, tip, goal, cancel=cancel
    )


def plan_to_configuration(
    scene: SceneGraph,
    config: Configuration,
    root: str,
    tip: str,
    goal: JointGoal,
    settings: MotionSettings | None = None,
    *,
    cancel: CancelToken | None = None,
) -> MotionResult:
    """:meth:`MotionPlanner.plan_to_configuration` with a planner of its own."""
    return MotionPlanner(settings, cache_size=1).plan_to_configuration(
        scene, config, root, tip, goal, cancel=cancel
    )


def plan_cartesian(
    scene: SceneGraph,
    config: Configuration,
    root: str,
    tip: str,
    T_world_target: npt.ArrayLike,
    settings: MotionSettings | None = None,
    *,
    cancel: CancelToken | None = None,
) -> MotionResult:
    """:meth:`MotionPlanner.plan_cartesian` with a planner of its own."""
    return MotionPlanner(settings, cache_size=1).plan_cartesian(
        scene, config, root, tip, T_world_target, cancel=cancel
    )
