"""Motion planning: OMPL over the scene graph's configuration space, inverse kinematics,
validity checking, path simplification and time parametrization.

The public API (importing this package is cheap: OMPL and Pinocchio load when used):

- :class:`MotionPlanner` (``plan_to_pose``, ``plan_to_configuration``,
  ``plan_cartesian``, ``translate``, ``solve_ik``), and the functions
  :func:`plan_to_pose`, :func:`plan_to_configuration`, :func:`plan_cartesian`;
- :class:`MotionSettings`, :class:`PoseGoal` and :class:`Orientation`,
  :class:`CancelToken`;
- :class:`MotionResult` (a timed :class:`~tmkit.plan.model.MotionSegment`, the final
  configuration, :class:`MotionStatistics`);
- :func:`verify_segment`, :func:`verify_segments`, :func:`verify_plan` and their
  :class:`VerificationReport`: the independent 1 cm re-check;
- errors: :class:`MotionError`, :class:`MotionPlanningError` (with ``colliding_frames``),
  :class:`MotionCancelledError`; planner names: :data:`PLANNER_NAMES`.
"""

from tmkit.motion.cancel import CancelToken
from tmkit.motion.errors import MotionCancelledError, MotionError, MotionPlanningError
from tmkit.motion.goals import Orientation, PoseGoal
from tmkit.motion.planner import (
    MotionPlanner,
    plan_cartesian,
    plan_to_configuration,
    plan_to_pose,
)
from tmkit.motion.planners.registry import (
    DEFAULT_PLANNER,
    OMPL_PLANNERS,
    OUR_PLANNERS,
    PLANNER_NAMES,
)
from tmkit.motion.result import MotionResult, MotionStatistics
from tmkit.motion.settings import MotionSettings
from tmkit.motion.verify import (
    VERIFY_RESOLUTION,
    VerificationFailure,
    VerificationReport,
    verify_plan,
    verify_segment,
    verify_segments,
)

__all__ = [
    "DEFAULT_PLANNER",
    "OMPL_PLANNERS",
    "OUR_PLANNERS",
    "PLANNER_NAMES",
    "VERIFY_RESOLUTION",
    "CancelToken",
    "MotionCancelledError",
    "MotionError",
    "MotionPlanner",
    "MotionPlanningError",
    "MotionResult",
    "MotionSettings",
    "MotionStatistics",
    "Orientation",
    "PoseGoal",
    "VerificationFailure",
    "VerificationReport",
    "plan_cartesian",
    "plan_to_configuration",
    "plan_to_pose",
    "verify_plan",
    "verify_segment",
    "verify_segments",
]
