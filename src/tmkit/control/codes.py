"""Result codes of execution, in the style of ros2_control's FollowJointTrajectory.

The values are those of ``tmkit_interfaces/action/Execute`` (the first six are also
``control_msgs/action/FollowJointTrajectory``'s), so the node passes them through.
"""

from __future__ import annotations

import enum


class ResultCode(enum.IntEnum):
    SUCCESSFUL = 0
    INVALID_GOAL = -1
    INVALID_JOINTS = -2
    OLD_HEADER_TIMESTAMP = -3
    PATH_TOLERANCE_VIOLATED = -4
    GOAL_TOLERANCE_VIOLATED = -5
    START_TOLERANCE_VIOLATED = -6
    GRASP_FAILED = -7
    REPARENT_REJECTED = -8
    STATE_LOST = -9
    CANCELED = -10

    @property
    def follow_joint_trajectory_code(self) -> int:
        """The nearest FollowJointTrajectory code (it has no grasp, state or cancel codes:
        a lost state counts as a path violation, a cancel as success, as ros2_control)."""
        if self.value >= ResultCode.GOAL_TOLERANCE_VIOLATED:
            return int(self.value)
        if self is ResultCode.CANCELED:
            return int(ResultCode.SUCCESSFUL)
        if self is ResultCode.START_TOLERANCE_VIOLATED:
            return int(ResultCode.INVALID_GOAL)
        return int(ResultCode.PATH_TOLERANCE_VIOLATED)
