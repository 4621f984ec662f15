"""The OMPL state space of a chain, and conversions between OMPL states and arrays.

The space is a ``RealVectorStateSpace`` over the chain's variables (root side first, one
dimension each, named like the variable), bounded by the joint limits. A revolute
variable without limits gets [-π, π] (the planner then never wraps around); a prismatic
one without limits cannot be planned for (a :class:`MotionError`).

OMPL is configured here, for the process: its log is silenced (library code never
prints), and :func:`seed_ompl` seeds its random number generators. OMPL's seed is
process-global: requests that must be reproducible must not plan concurrently in one
process.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.motion.errors import MotionError
from tmkit.scene.chain import Chain
from tmkit.scene.frame import JointKind
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]


def planning_bounds(graph: SceneGraph, chain: Chain) -> tuple[FloatArray, FloatArray]:
    """Finite (lower, upper) bounds of the chain's variables (rad or m)."""
    lower, upper = chain.lower.copy(), chain.upper.copy()
    kinds = {
        frame.joint.variable: frame.joint.kind
        for frame in (graph[name] for name in chain.frames)
        if frame.joint is not None
    }
    for i, name in enumerate(chain.variables):
        if math.isfinite(lower[i]) and math.isfinite(upper[i]):
            continue
        if kinds.get(name) != JointKind.REVOLUTE:
            raise MotionError(
                f"variable '{name}' has no limits, so no motion can be planned over it",
                expected="limits for every prismatic variable of the chain (URDF or scene file)",
            )
        lower[i] = lower[i] if math.isfinite(lower[i]) else -math.pi
        upper[i] = upper[i] if math.isfinite(upper[i]) else math.pi
        if lower[i] >= upper[i]:
            lower[i], upper[i] = -math.pi, math.pi
    return lower, upper


def quiet_ompl() -> None:
    """Silence OMPL's console log (process-wide; library code never prints)."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generator of per-instance seeds (``seed`` ≥ 0; OMPL refuses 0, so it
    gets ``seed + 1``). Every OMPL object made afterwards draws its seed from it in
    order, so the same calls after the same seed sample the same numbers."""
    from ompl import util as ou

    quiet_ompl()
    ou.RNG.setSeed(int(seed) % (2**31 - 2) + 1)


def make_space(names: Sequence[str], lower: FloatArray, upper: FloatArray) -> Any:
    """A bounded ``RealVectorStateSpace`` with one named dimension per variable."""
    from ompl import base as ob

    space = ob.RealVectorStateSpace(len(names))
    bounds = ob.RealVectorBounds(len(names))
    for i, (low, high) in enumerate(zip(lower, upper, strict=True)):
        bounds.setLow(i, float(low))
        bounds.setHigh(i, float(high))
        space.setDimensionName(i, names[i])
    space.setBounds(bounds)
    return space


def to_state(space: Any, values: npt.ArrayLike) -> Any:
    """A new state of ``space`` holding ``values`` (owned by Python: never free it)."""
    state = space.allocState()
    for i, value in enumerate(np.asarray(values, dtype=np.float64)):
        state[i] = float(value)
    return state


def values_of(state: Any, dimension: int) -> FloatArray:
    """The values of a real-vector state."""
    return np.array([state[i] for i in range(dimension)], dtype=np.float64)


def path_values(path: Any, dimension: int) -> FloatArray:
    """The states of a ``PathGeometric`` as an (n, dimension) array."""
    return np.array(
        [values_of(path.getState(i), dimension) for i in range(path.getStateCount())],
        dtype=np.float64,
    ).reshape(-1, dimension)


def resolution_fraction(space: Any, resolution: float) -> float:
    """OMPL's validity-checking resolution (a fraction of the space's extent) for a
    largest joint-space step of ``resolution`` (rad, Euclidean)."""
    extent = float(space.getMaximumExtent())
    return min(1.0, resolution / extent) if extent > 0.0 else 1.0
