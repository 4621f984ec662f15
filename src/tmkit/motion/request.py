"""One planning request, checked and made ready: the chain and its reduced model, the
validity checker with the request's collision log, the planning bounds, the start, the
settings and the time budget; and the goals of a request (IK solutions, joint values).

Everything a caller can get wrong is caught here, with an error that says what:
:class:`~tmkit.motion.errors.MotionError` for malformed input (an unknown variable, a
value that is not finite, a configuration of another scene), and
:class:`~tmkit.motion.errors.MotionPlanningError` for a start or goal that cannot be
planned from or to (outside the limits, in collision — with the colliding frames).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.motion import ik
from tmkit.motion.cancel import Budget, CancelToken
from tmkit.motion.errors import MotionError, MotionPlanningError
from tmkit.motion.goals import PoseGoal
from tmkit.motion.models import ModelCache
from tmkit.motion.settings import MotionSettings
from tmkit.motion.space import planning_bounds
from tmkit.motion.validity import ChainValidity
from tmkit.scene.chain import Chain
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]
JointGoal = Mapping[str, float] | Configuration | npt.ArrayLike
#: Start values may exceed the limits by this much (rounding), rad or m; they are clipped.
START_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Request:
    """A request ready to plan (see the module docstring)."""

    scene: SceneGraph
    config: Configuration
    chain: Chain
    validity: ChainValidity
    bounds: tuple[FloatArray, FloatArray]
    start: FloatArray
    settings: MotionSettings
    budget: Budget


def make_request(
    models: ModelCache,
    scene: SceneGraph,
    config: Configuration,
    root: str,
    tip: str,
    settings: MotionSettings,
    cancel: CancelToken | None,
) -> Request:
    """Check the start and build what planning needs (its budget starts now)."""
    budget = Budget(settings.timeout, cancel)
    budget.check()
    if not np.all(np.isfinite(config.vector)):
        raise MotionError("the start configuration holds a value that is not finite")
    chain = models.chain(scene, root, tip, config)
    validity = ChainValidity(models.models(scene).checker, chain)
    start = np.array(config.vector[chain.indices], dtype=np.float64)
    bounds = planning_bounds(scene, chain)
    outside = [
        f"{name} = {value:.6g} (limits [{low:.6g}, {high:.6g}])"
        for name, value, low, high in zip(chain.variables, start, *bounds, strict=True)
        if not low - START_TOLERANCE <= value <= high + START_TOLERANCE
    ]
    if outside:
        raise MotionPlanningError("the start is outside the joint limits: " + "; ".join(outside))
    start = np.clip(start, *bounds)
    if not validity.is_valid(start, examine=True):
        pairs = validity.colliding_pairs(start)
        raise MotionPlanningError(
            "the start configuration is in collision: " + pairs_text(pairs),
            colliding_frames=pairs,
        )
    return Request(scene, config, chain, validity, bounds, start, settings, budget)


def ik_goals(request: Request, goal: PoseGoal, wanted: int) -> list[FloatArray]:
    """Up to ``wanted`` distinct collision-free IK solutions (chain values); a
    :class:`MotionPlanningError` saying why there is none."""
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


def joint_goal(request: Request, goal: JointGoal) -> FloatArray:
    """The chain values of ``goal`` (a mapping of chain variables — the others keep their
    start values —, a configuration of the scene, or values in chain order), checked to
    be within the limits and collision-free."""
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
                f"a joint goal of this chain has {len(chain.variables)} values, not {values.size}",
                expected=f"values for: {', '.join(chain.variables)}",
            )
    if not np.all(np.isfinite(values)):
        raise MotionError("the goal configuration holds a value that is not finite")
    outside = [
        name
        for name, value, low, high in zip(chain.variables, values, *request.bounds, strict=True)
        if not low <= value <= high
    ]
    if outside:
        raise MotionPlanningError(
            f"the goal configuration is outside the joint limits of {', '.join(outside)}"
        )
    if not request.validity.is_valid(values, examine=True):
        pairs = request.validity.colliding_pairs(values)
        raise MotionPlanningError(
            "the goal configuration is in collision: " + pairs_text(pairs),
            colliding_frames=pairs,
        )
    return values


def pairs_text(pairs: tuple[tuple[str, str], ...]) -> str:
    """``a–b, c–d`` for at most six pairs."""
    shown = ", ".join(f"{a}–{b}" for a, b in pairs[:6])
    return shown + (f" (and {len(pairs) - 6} more)" if len(pairs) > 6 else "")
