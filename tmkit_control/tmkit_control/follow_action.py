"""FollowJointTrajectory (/control/follow_joint_trajectory) with ros2_control's
semantics: positions only → linear, with velocities → cubic, with accelerations →
quintic interpolation; a goal may name a subset of the joints (the others hold);
invalid goals (unknown joints, NaN, limits, non-increasing times, too fast, a first
point at t = 0 away from the current position, a header stamp whose whole trajectory
lies in the past) are rejected at goal time with the reason logged; tolerances per
joint (0 → the node's default, −1 → none); a new goal preempts the running one (it
ends canceled); a cancel decelerates and holds (result SUCCESSFUL, as ros2_control).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
from control_msgs.action import FollowJointTrajectory
from rclpy.action import ActionServer, CancelResponse, GoalResponse

from tmkit.control.codes import ResultCode
from tmkit.control.controller import CLOCK_WENT_BACK, CLOCK_WENT_BACK_REASON, SegmentState
from tmkit.control.errors import GoalRejectedError
from tmkit.control.motion import Interpolation, Motion, build_motion
from tmkit.control.segment import Segment
from tmkit_control.convert import point_msg, seconds, tolerances_of, trajectory_of

if TYPE_CHECKING:
    from tmkit_control.node import ControlNode

POLL_PERIOD = 0.01
FEEDBACK_PERIOD = 0.05


class FollowServer:
    def __init__(self, node: ControlNode) -> None:
        self.node = node
        self.server = ActionServer(
            node,
            FollowJointTrajectory,
            "/control/follow_joint_trajectory",
            self.execute,
            goal_callback=self.on_goal,
            cancel_callback=lambda _handle: CancelResponse.ACCEPT,
            callback_group=node.actions,
        )

    # ------------------------------------------------------------ checks
    def _start_time(self, goal: Any) -> float:
        """When the trajectory starts, s on the ROS clock (0 = at once)."""
        stamp = goal.trajectory.header.stamp
        return stamp.sec + stamp.nanosec * 1e-9

    def _motion(self, goal: Any) -> Motion:
        node = self.node
        if not node.loop.initialized:
            raise GoalRejectedError("no joint state yet", ResultCode.INVALID_GOAL)
        if goal.multi_dof_trajectory.points:
            raise GoalRejectedError("multi-DOF trajectories are not supported")
        spec = trajectory_of(goal.trajectory, "the trajectory", require_times=True)
        indices = node.joints.indices(spec.joint_names, "the trajectory")
        reference = node.loop.status().reference[indices].copy()
        start = self._start_time(goal)
        if start > 0.0 and spec.times is not None:
            now = node.ros_clock.now().nanoseconds * 1e-9
            if start + float(spec.times[-1]) < now:
                raise GoalRejectedError(
                    f"the trajectory's header stamp {start:.3f} s plus its duration "
                    f"{float(spec.times[-1]):.3f} s lies in the past (now {now:.3f} s)",
                    ResultCode.OLD_HEADER_TIMESTAMP,
                )
        if spec.times is not None and spec.times[0] == 0.0:
            gap = np.abs(spec.positions[0] - reference)
            tolerance = node.params.start_tolerance
            if np.any(gap > tolerance):
                k = int(np.argmax(gap))
                raise GoalRejectedError(
                    f"the trajectory's first point is at t = 0 but joint {spec.joint_names[k]} "
                    f"is {gap[k]:.4g} away from it",
                    expected=f"a first point within {tolerance} of the current position, "
                    "or a first time_from_start above 0",
                )
        return build_motion(
            spec,
            node.joints,
            interpolation=Interpolation.AS_GIVEN,
            start=reference,
            what="the trajectory",
        )

    def on_goal(self, goal: Any) -> GoalResponse:
        if self.node.slot.busy_with_plan():
            self.node.get_logger().warning("FollowJointTrajectory goal rejected: a plan is running")
            return GoalResponse.REJECT
        try:
            self._motion(goal)
        except GoalRejectedError as error:
            self.node.get_logger().warning(
                f"FollowJointTrajectory goal rejected ({error.code.name}): {error}"
            )
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    # ------------------------------------------------------------ running
    def execute(self, handle: Any) -> FollowJointTrajectory.Result:
        node = self.node
        goal = handle.request
        result = FollowJointTrajectory.Result()
        token = node.slot.claim("follow")
        if token is None:
            return self._end(handle, result, ResultCode.INVALID_GOAL, "a plan is running")
        try:
            start = self._start_time(goal)
            while start > 0.0 and node.ros_clock.now().nanoseconds * 1e-9 < start:
                if handle.is_cancel_requested:
                    return self._end(handle, result, ResultCode.CANCELED, "canceled before start")
                time.sleep(POLL_PERIOD)
            try:
                motion = self._motion(goal)
                segment = self._segment(goal, motion)
            except GoalRejectedError as error:
                return self._end(handle, result, error.code, str(error))
            node.loop.submit(segment)
            return self._watch(handle, token, segment, result)
        finally:
            node.slot.release(token)

    def _segment(self, goal: Any, motion: Motion) -> Segment:
        node, p = self.node, self.node.params
        names = [node.joints.names[i] for i in motion.indices]
        path = tolerances_of(names, goal.path_tolerance, p.path_tolerance, "path_tolerance")
        final = tolerances_of(names, goal.goal_tolerance, p.goal_tolerance, "goal_tolerance")
        goal_time = seconds(goal.goal_time_tolerance) or p.goal_time_tolerance
        moved = {int(i) for i in motion.indices}
        overlap = [len(moved & arm) for arm in node.arm_indices]
        arm = int(np.argmax(overlap)) if overlap else 0
        return Segment(motion, path, final, goal_time, arm=arm, tag=node.next_tags(1))

    def _watch(
        self, handle: Any, token: int, segment: Segment, result: FollowJointTrajectory.Result
    ) -> FollowJointTrajectory.Result:
        node = self.node
        loop = node.loop
        last_feedback = 0.0
        stopping_for: tuple[ResultCode, str] | None = None
        stop_ticks = 0
        while True:
            time.sleep(POLL_PERIOD)
            status = loop.status()
            if stopping_for is None and handle.is_cancel_requested:
                loop.request_stop()
                stopping_for = (ResultCode.CANCELED, "canceled: the robot stopped and holds")
                stop_ticks = status.ticks
            if stopping_for is None and node.slot.preempted(token):
                return self._end(handle, result, ResultCode.CANCELED, "preempted by a new goal")
            if stopping_for is not None:
                if status.ticks >= stop_ticks + 2 and not status.stopping:
                    return self._end(handle, result, *stopping_for)
                continue
            if status.tag != segment.tag:
                continue
            if status.state is SegmentState.SUCCEEDED:
                return self._end(handle, result, ResultCode.SUCCESSFUL, "")
            if status.state in (SegmentState.FAILED, SegmentState.CANCELED):
                stopping_for = (status.code, self._failure(status))
                stop_ticks = status.ticks
                continue
            now = time.monotonic()
            if now - last_feedback >= FEEDBACK_PERIOD:
                last_feedback = now
                handle.publish_feedback(self._feedback(segment))

    def _failure(self, status: Any) -> str:
        if status.code is ResultCode.STATE_LOST and status.fault_age == CLOCK_WENT_BACK:
            return f"{CLOCK_WENT_BACK_REASON}: holding position"
        if status.code is ResultCode.STATE_LOST:
            return (
                f"joint states stopped arriving (none for {status.fault_age * 1000:.1f} ms, "
                f"more than {self.node.params.lost_timeout * 1000:g} ms): holding position"
            )
        name = self.node.joints.names[status.failed_joint] if status.failed_joint >= 0 else "?"
        which = "path" if status.code is ResultCode.PATH_TOLERANCE_VIOLATED else "goal"
        return (
            f"joint {name}: tracking error {status.failed_error:.4g} above the {which} "
            f"tolerance {status.failed_limit:.4g} at {status.segment_time:.3f} s"
        )

    def _feedback(self, segment: Segment) -> FollowJointTrajectory.Feedback:
        node = self.node
        idx = segment.motion.indices
        q, v = node.measured()
        desired = node.loop.status().desired[idx].copy()
        feedback = FollowJointTrajectory.Feedback()
        feedback.header.stamp = node.ros_clock.now().to_msg()
        feedback.joint_names = [node.joints.names[i] for i in idx]
        feedback.desired = point_msg(desired)
        feedback.actual = point_msg(q[idx], v[idx])
        feedback.error = point_msg(desired - q[idx])
        return feedback

    def _end(
        self, handle: Any, result: FollowJointTrajectory.Result, code: ResultCode, message: str
    ) -> FollowJointTrajectory.Result:
        result.error_code = code.follow_joint_trajectory_code
        result.error_string = message
        if code is ResultCode.SUCCESSFUL:
            handle.succeed()
        elif code is ResultCode.CANCELED and handle.is_cancel_requested:
            handle.canceled()
        else:  # failures, and a preempted goal (rclpy cancels only on request)
            handle.abort()
        if code is not ResultCode.SUCCESSFUL:
            self.node.get_logger().info(f"trajectory ended ({code.name}): {message}")
        return result
