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
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from tmkit.motion.cancel import CancelToken
from tmkit.motion.cartesian import cartesian_path
from tmkit.motion.errors import MotionError, MotionPlanningError
from tmkit.motion.goals import PoseGoal, pose_goal
from tmkit.motion.models import ModelCache
from tmkit.motion.planning import JointPath, plan_path
from tmkit.motion.request import JointGoal, Request, ik_goals, joint_goal, make_request
from tmkit.motion.result import MotionResult, MotionStatistics, path_length, timed_segment
from tmkit.motion.settings import MotionSettings
from tmkit.motion.verify import verify_segment
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]
#: A planning step of a request: its waypoints (and the OMPL path's figures) for settings.
Plan = Callable[[MotionSettings], tuple[FloatArray, JointPath | None]]
#: A motion failing the re-check is planned again at this fraction of the resolution.
RETRY_RESOLUTION_FACTOR = 0.25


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
            return self._finish(request, self._stay(request), ik_time=0.0)
        solutions = ik_goals(request, target, request.settings.ik_solutions)
        ik_time = time.monotonic() - began

        def plan(settings: MotionSettings) -> tuple[FloatArray, JointPath | None]:
            path = plan_path(
                request.validity,
                request.chain.variables,
                request.bounds,
                request.start,
                solutions,
                settings,
                request.budget,
            )
            return path.waypoints, path

        return self._finish(request, plan, ik_time=ik_time, goal_states=len(solutions))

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
        q_goal = joint_goal(request, goal)
        if float(np.max(np.abs(q_goal - request.start))) <= 1e-12:
            return self._finish(request, self._stay(request), ik_time=0.0)

        def plan(settings: MotionSettings) -> tuple[FloatArray, JointPath | None]:
            path = plan_path(
                request.validity,
                request.chain.variables,
                request.bounds,
                request.start,
                [q_goal],
                settings,
                request.budget,
            )
            return path.waypoints, path

        return self._finish(request, plan, ik_time=0.0, goal_states=1)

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

        def plan(settings: MotionSettings) -> tuple[FloatArray, JointPath | None]:
            waypoints = cartesian_path(
                request.chain,
                request.validity,
                request.bounds,
                request.start,
                target.T_world_tip,
                settings,
                request.budget,
            )
            return waypoints, None

        return self._finish(request, plan, ik_time=0.0)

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
        chain = self.models.chain(scene, root, tip, config)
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
        solutions = ik_goals(request, pose_goal(goal), count)
        indices = request.chain.indices
        return tuple(config.with_vector_at(indices, q) for q in solutions)

    # ------------------------------------------------------------------ parts
    def _request(
        self,
        scene: SceneGraph,
        config: Configuration,
        root: str,
        tip: str,
        settings: MotionSettings | None,
        cancel: CancelToken | None,
    ) -> Request:
        chosen = settings if settings is not None else self.settings
        return make_request(self.models, scene, config, root, tip, chosen, cancel)

    @staticmethod
    def _stay(request: Request) -> Plan:
        def stay(settings: MotionSettings) -> tuple[FloatArray, JointPath | None]:
            return np.array([request.start]), None

        return stay

    def _finish(
        self, request: Request, plan: Plan, *, ik_time: float, goal_states: int = 0
    ) -> MotionResult:
        """Run ``plan``, time its waypoints and verify them independently. A motion that
        fails the re-check (the planner's joint-space resolution let a thin obstacle slip
        between two checks) is planned once more at :data:`RETRY_RESOLUTION_FACTOR` of the
        resolution before the request fails."""
        settings, chain = request.settings, request.chain
        verify_time = 0.0
        for attempt in (1, 2):
            began = time.monotonic()
            waypoints, path = plan(settings)
            run_time = time.monotonic() - began
            segment = timed_segment(request.scene.variables, chain.variables, waypoints, settings)
            if not settings.verify or len(segment.waypoints) < 2:
                break
            began = time.monotonic()
            report = verify_segment(request.scene, request.config, segment, models=self.models)
            verify_time += time.monotonic() - began
            if report.failure is None:
                break
            if attempt == 2 or request.budget.expired():
                raise MotionPlanningError(
                    "the motion found failed the independent 1 cm re-check: "
                    + report.failure.describe(),
                    colliding_frames=report.failure.colliding_frames,
                )
            settings = settings.with_(resolution=settings.resolution * RETRY_RESOLUTION_FACTOR)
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
            attempts=attempt,
        )
        if path is not None:
            stats = replace(
                stats,
                planning_time=path.planning_time,
                simplify_time=path.simplify_time,
                raw_waypoints=path.raw_waypoints,
            )
        elif goal_states == 0:  # a Cartesian motion: its IK steps are its planning
            stats = replace(stats, planning_time=run_time)
        final = request.config.with_vector_at(chain.indices, segment.end)
        return MotionResult(segment, final, stats)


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
