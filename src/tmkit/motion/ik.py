"""Inverse kinematics of a chain: damped least squares with random restarts.

One descent (:func:`descend`) iterates, from a seed within the joint limits,

    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e,   q ← clip(q + s·Δq, lower, upper)

where ``e`` stacks the position error (m, world axes) and the rotation error (rad, world
axes: ``log(R_goal R_tipᵀ)`` for a full orientation; for ``ABOUT_Z`` the rotation that
turns the tip's z axis onto the goal's, with the Jacobian's angular rows projected off
the tip's z axis so the free rotation is not constrained), ``J`` the matching rows of
the tip's Jacobian on the chain's reduced Pinocchio model, ``s`` ≤ 1 a scale keeping
every joint's step ≤ :data:`MAX_STEP`. It stops when the goal's tolerances are met (the
pose then checked by forward kinematics), or at :data:`ITERATIONS`, or when the error
stalls.

:func:`solve` gathers distinct solutions: the first descent starts at the start
configuration (the nearest solution, usually), the others from configurations drawn
uniformly within the limits by a seeded numpy generator. A solution is kept only if
``accept`` says so (collision-free) and it is farther than :data:`DISTINCT` from the ones
kept already.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.motion.cancel import Budget
from tmkit.motion.goals import Orientation, PoseGoal
from tmkit.scene.chain import Chain

FloatArray = npt.NDArray[np.float64]

#: Damping λ of the least squares (m or rad): keeps steps bounded near singularities.
DAMPING = 0.05
#: Largest change of one joint in one iteration, rad (or m).
MAX_STEP = 0.3
#: Iterations of one descent.
ITERATIONS = 150
#: A descent whose error has not shrunk by 1 % in this many iterations stops.
STALL = 25
#: Solutions closer than this (rad, Euclidean over the chain) count as one.
DISTINCT = 0.05


@dataclass(frozen=True)
class IkResult:
    """Solutions found (chain values, the first from the start seed if it converged) and
    how the search went: descents run, converged, rejected by ``accept``."""

    solutions: tuple[FloatArray, ...]
    descents: int
    converged: int
    rejected: int


def rotation_vector(R: FloatArray) -> FloatArray:
    """The rotation vector (axis × angle, rad) of rotation matrix ``R``."""
    cosine = max(-1.0, min(1.0, (float(np.trace(R)) - 1.0) / 2.0))
    angle = math.acos(cosine)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-9:
        return axis / 2.0
    if math.pi - angle < 1e-6:  # near a half turn: the axis from the symmetric part
        symmetric = (R + np.eye(3)) / 2.0
        column = int(np.argmax(np.diag(symmetric)))
        direction = symmetric[:, column] / math.sqrt(max(symmetric[column, column], 1e-12))
        return direction * angle
    return axis * (angle / (2.0 * math.sin(angle)))


def _residual(
    goal: PoseGoal, T: FloatArray, J: FloatArray
) -> tuple[FloatArray, FloatArray, float, float]:
    """(error e, Jacobian rows, position error m, rotation error rad) at tip pose ``T``."""
    position = goal.position - T[:3, 3]
    position_error = float(np.linalg.norm(position))
    R_goal, R = goal.T_world_tip[:3, :3], T[:3, :3]
    if goal.orientation is Orientation.POSITION:
        return position, J[:3], position_error, 0.0
    if goal.orientation is Orientation.FULL:
        rotation = rotation_vector(R_goal @ R.T)
        return (
            np.concatenate([position, rotation]),
            J,
            position_error,
            float(np.linalg.norm(rotation)),
        )
    z, z_goal = R[:, 2], R_goal[:, 2]
    cross = np.cross(z, z_goal)
    sine, cosine = float(np.linalg.norm(cross)), float(np.dot(z, z_goal))
    angle = math.atan2(sine, cosine)
    if sine > 1e-12:
        rotation = cross * (angle / sine)
    elif cosine < 0.0:  # opposite: turn about any axis normal to z
        normal = np.cross(z, [1.0, 0.0, 0.0])
        if np.linalg.norm(normal) < 1e-6:
            normal = np.cross(z, [0.0, 1.0, 0.0])
        rotation = normal / np.linalg.norm(normal) * math.pi
    else:
        rotation = np.zeros(3)
    projector = np.eye(3) - np.outer(z, z)
    rows = np.vstack([J[:3], projector @ J[3:]])
    return np.concatenate([position, rotation]), rows, position_error, abs(angle)


def descend(
    chain: Chain,
    goal: PoseGoal,
    seed: npt.ArrayLike,
    bounds: tuple[FloatArray, FloatArray],
    iterations: int = ITERATIONS,
) -> FloatArray | None:
    """One damped-least-squares descent from ``seed`` within ``bounds`` (lower, upper);
    the chain values reaching the goal within its tolerances (checked by forward
    kinematics), or ``None``."""
    lower, upper = bounds
    q = np.clip(np.array(seed, dtype=np.float64), lower, upper)
    best, since = math.inf, 0
    damping = DAMPING**2
    for _ in range(iterations):
        T = chain.fk(q)
        J = chain.jacobian(q)
        e, rows, position_error, rotation_error = _residual(goal, T, J)
        if position_error <= goal.position_tolerance and rotation_error <= goal.rotation_tolerance:
            return q if goal.satisfied_by(chain.fk(q)) else None
        size = position_error + rotation_error
        if size < 0.99 * best:
            best, since = size, 0
        else:
            since += 1
            if since >= STALL:
                return None
        step = rows.T @ np.linalg.solve(rows @ rows.T + damping * np.eye(len(e)), e)
        largest = float(np.max(np.abs(step)))
        if largest > MAX_STEP:
            step *= MAX_STEP / largest
        q = np.clip(q + step, lower, upper)
    return None


def solve(
    chain: Chain,
    goal: PoseGoal,
    start: npt.ArrayLike,
    bounds: tuple[FloatArray, FloatArray],
    rng: np.random.Generator,
    *,
    restarts: int,
    wanted: int,
    accept: Callable[[FloatArray], bool],
    budget: Budget | None = None,
) -> IkResult:
    """Up to ``wanted`` distinct accepted solutions from at most ``restarts`` descents
    (the first from ``start``, the others from uniform draws within ``bounds``). Stops
    early when the budget runs out (and raises
    :class:`~tmkit.motion.errors.MotionCancelledError` if it was cancelled)."""
    solutions: list[FloatArray] = []
    converged = rejected = descents = 0
    for attempt in range(restarts):
        if budget is not None:
            budget.check()
            if budget.expired() and attempt > 0:
                break
        seed = start if attempt == 0 else rng.uniform(*bounds)
        descents += 1
        q = descend(chain, goal, seed, bounds)
        if q is None:
            continue
        converged += 1
        if any(float(np.linalg.norm(q - other)) < DISTINCT for other in solutions):
            continue
        if not accept(q):
            rejected += 1
            continue
        solutions.append(q)
        if len(solutions) >= wanted:
            break
    return IkResult(tuple(solutions), descents, converged, rejected)
