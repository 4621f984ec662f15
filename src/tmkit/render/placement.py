"""Where a plan puts its objects, and how far from there an execution left them.

A plan's final object positions come from its kinematic replay
(:func:`tmkit.render.plan_replay.replay_plan`): the last sample of each movable object's
pose in the timeline, in the scene's root frame. The placement error of an object is the
distance between that position and the one measured after the execution (for example the
simulation's ``/sim/object_poses``), in m. Orientation is reported too, as the angle of
the rotation between the planned and measured orientations (rad), since a glass that
tipped over is misplaced even at the right position.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.render.errors import RenderError
from tmkit.render.timeline import Timeline

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Placement:
    """One object's outcome: ``planned`` and ``measured`` poses (``x y z qx qy qz qw``,
    root frame, m), the ``position_error`` (m) and ``angle_error`` (rad) between them."""

    name: str
    planned: tuple[float, ...]
    measured: tuple[float, ...]
    position_error: float
    angle_error: float

    def describe(self) -> str:
        return (
            f"{self.name}: {self.position_error * 1000:.1f} mm, "
            f"{math.degrees(self.angle_error):.1f} deg"
        )


def planned_final_poses(timeline: Timeline) -> dict[str, FloatArray]:
    """Each object's pose at the end of ``timeline`` (x y z qx qy qz qw, root frame)."""
    last = timeline.object_poses[-1]
    return {name: last[i].copy() for i, name in enumerate(timeline.objects)}


def angle_between(q_a: npt.ArrayLike, q_b: npt.ArrayLike) -> float:
    """The angle (rad, 0..π) of the rotation from unit quaternion ``q_a`` to ``q_b``
    (``x y z w``; either sign of a quaternion is the same rotation)."""
    a, b = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if not (na > 0.0 and nb > 0.0):
        raise RenderError(f"a quaternion of zero length: {list(a)} or {list(b)}")
    dot = min(abs(float(np.dot(a, b))) / (na * nb), 1.0)
    return 2.0 * math.acos(dot)


def placement_errors(
    planned: Mapping[str, npt.ArrayLike], measured: Mapping[str, npt.ArrayLike]
) -> tuple[Placement, ...]:
    """The placement of every planned object, worst first. ``measured`` must hold a pose
    for each (extra measured objects are ignored): a missing one is a
    :class:`RenderError` naming it and the objects measured."""
    missing = sorted(set(planned) - set(measured))
    if missing:
        raise RenderError(
            f"no measured pose for {', '.join(missing)}", expected=one_of(sorted(measured))
        )
    result = []
    for name, plan_pose in planned.items():
        p, m = np.asarray(plan_pose, dtype=float), np.asarray(measured[name], dtype=float)
        if (
            p.shape != (7,)
            or m.shape != (7,)
            or not (np.all(np.isfinite(p)) and np.all(np.isfinite(m)))
        ):
            raise RenderError(
                f"the poses of {name} are not 7 finite numbers: {list(p)}, {list(m)}",
                expected="x y z qx qy qz qw",
            )
        result.append(
            Placement(
                name=name,
                planned=tuple(float(v) for v in p),
                measured=tuple(float(v) for v in m),
                position_error=float(np.linalg.norm(p[:3] - m[:3])),
                angle_error=angle_between(p[3:], m[3:]),
            )
        )
    return tuple(sorted(result, key=lambda r: -r.position_error))
