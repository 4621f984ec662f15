"""Settings of a motion-planning request (a frozen value, checked when made).

Units: times in s; joint-space distances in rad (m for prismatic variables), measured
as the Euclidean norm over the chain's variables; workspace distances in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from tmkit.motion.errors import MotionError
from tmkit.motion.planners.registry import DEFAULT_PLANNER, check_planner_name

#: Velocity (rad/s or m/s) of a variable whose URDF gives none.
DEFAULT_VELOCITY_LIMIT = 1.0


@dataclass(frozen=True)
class MotionSettings:
    """How to plan one motion.

    - ``planner``: a name of :data:`~tmkit.motion.planners.PLANNER_NAMES`.
    - ``timeout``: the time for the whole request (inverse kinematics, planning,
      simplification), s.
    - ``resolution``: motion validation step: consecutive states checked along a straight
      joint-space motion are at most this far apart (Euclidean norm over the chain's
      variables, rad; so no joint moves more than this between checks). Near 1 cm at the
      Baxter's hand for its shoulder joints.
    - ``seed``: random seed (≥ 0) of OMPL's sampling and of the IK restarts; the same seed
      gives the same path (see :mod:`~tmkit.motion.planners.registry` for exceptions).
    - ``simplify`` / ``simplify_time``: shorten the path with OMPL's PathSimplifier (at
      most ``simplify_time`` s), then re-validate it.
    - ``velocity_scale``: in (0, 1]: velocity limits × scale, acceleration limits × scale².
    - ``acceleration_time``: URDF gives no acceleration limits; a variable's limit is its
      velocity limit divided by this time (s): it reaches full speed in that time.
    - ``ik_restarts``: how many IK descents at most (the first from the start, the rest
      from random configurations within the limits); ``ik_solutions``: how many distinct
      collision-free solutions to gather as goal states.
    - ``planner_range``: longest extension of tree planners, rad (``None``: OMPL's 20 % of
      the space's extent).
    - ``optimize``: optimizing planners (RRTstar, ...) use the whole time to improve the
      path; otherwise they return their first solution.
    - ``cartesian_step`` / ``cartesian_angle_step``: the IK step of straight-line
      Cartesian motion, m and rad; ``cartesian_joint_jump``: the largest change of any
      joint between two steps, rad (more is a discontinuity, a failure);
      ``cartesian_line_tolerance``: how far (m) the hand may leave the straight line
      between the waypoints kept.
    - ``verify``: re-check the result independently (1 cm at the moving frames) before
      returning it.
    """

    planner: str = DEFAULT_PLANNER
    timeout: float = 3.0
    resolution: float = 0.01
    seed: int = 1
    simplify: bool = True
    simplify_time: float = 0.5
    velocity_scale: float = 1.0
    acceleration_time: float = 0.5
    ik_restarts: int = 60
    ik_solutions: int = 4
    planner_range: float | None = None
    optimize: bool = False
    cartesian_step: float = 0.005
    cartesian_angle_step: float = 0.05
    cartesian_joint_jump: float = 0.15
    cartesian_line_tolerance: float = 0.002
    verify: bool = True

    def __post_init__(self) -> None:
        check_planner_name(self.planner)
        for name in (
            "timeout",
            "resolution",
            "simplify_time",
            "acceleration_time",
            "cartesian_step",
            "cartesian_angle_step",
            "cartesian_joint_jump",
            "cartesian_line_tolerance",
        ):
            _positive(name, getattr(self, name))
        if self.planner_range is not None:
            _positive("planner_range", self.planner_range)
        if not (isinstance(self.velocity_scale, float | int) and 0.0 < self.velocity_scale <= 1.0):
            raise MotionError(
                f"motion setting velocity_scale is {self.velocity_scale!r}",
                expected="a number in (0, 1]",
            )
        for name, least in (("seed", 0), ("ik_restarts", 1), ("ik_solutions", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise MotionError(
                    f"motion setting {name} is {value!r}", expected=f"an integer ≥ {least}"
                )

    def with_(self, **changes: object) -> MotionSettings:
        """A copy with ``changes`` (checked; unknown names are a :class:`MotionError`)."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            from tmkit.errors import one_of

            raise MotionError(f"unknown motion setting '{unknown[0]}'", expected=one_of(known))
        return replace(self, **changes)  # type: ignore[arg-type]


def _positive(name: str, value: object) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, float | int)
        or not math.isfinite(value)
        or value <= 0.0
    ):
        raise MotionError(f"motion setting {name} is {value!r}", expected="a finite number > 0")
