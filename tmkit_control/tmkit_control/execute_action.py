"""The Execute action (/control/execute): runs a task–motion plan with its grasps.

The goal is checked as soon as it runs, before anything moves (against the scene,
the joint limits and the measured state): an invalid plan ends at once, aborted with
the result code and the reason in ``error_string`` (an action's goal response has no
room for a reason; the result has). While a plan runs, other goals are rejected.
The plan itself runs in :class:`~tmkit.control.execution.PlanExecution`, driven here at
~100 Hz with the loop's status and the measurements; feedback goes out at ~20 Hz.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse

from tmkit.control.codes import ResultCode
from tmkit.control.errors import GoalRejectedError
from tmkit.control.execution import (
    CallContacts,
    CallReparent,
    ExecutionSettings,
    Finish,
    PlanExecution,
    RunSegment,
    StopMotion,
)
from tmkit.control.motion import Timing
from tmkit.control.program import CompileSettings, compile_plan
from tmkit_control.convert import plan_of, seconds
from tmkit_interfaces.action import Execute
from tmkit_interfaces.msg import AllowedCollision
from tmkit_interfaces.srv import ApplyReparent, ChangeContacts

if TYPE_CHECKING:
    from tmkit_control.node import ControlNode

ADVANCE_PERIOD = 0.01  # s between steps of the state machine
FEEDBACK_PERIOD = 0.05  # s between feedback messages


class NodeSensing:
    """The machine's view of the world, from the node's latest measurements."""

    def __init__(self, node: ControlNode) -> None:
        self.node = node
        self._finger_index = [node.joints.index_of(g.joint) for g in node.grippers.grippers]

    def finger(self, gripper: int) -> tuple[float, float]:
        q, v = self.node.measured()
        k = self._finger_index[gripper]
        return float(q[k]), float(v[k])

    def end_effector_pose(self, gripper: int) -> np.ndarray:
        q, _ = self.node.measured()
        frame = self.node.grippers[gripper].end_effector
        return self.node.kinematics.T_world(frame, self.node.scene_vector(q))

    def object_pose(self, frame: str) -> np.ndarray | None:
        return self.node.objects.pose(frame)


class ExecuteServer:
    def __init__(self, node: ControlNode) -> None:
        self.node = node
        self.sensing = NodeSensing(node)
        self.server = ActionServer(
            node,
            Execute,
            "/control/execute",
            self.execute,
            goal_callback=self.on_goal,
            cancel_callback=lambda _handle: CancelResponse.ACCEPT,
            callback_group=node.actions,
        )

    def on_goal(self, _goal: Any) -> GoalResponse:
        if self.node.slot.busy_with_plan():
            self.node.get_logger().warning("Execute goal rejected: a plan is running")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def execute(self, handle: Any) -> Execute.Result:
        node = self.node
        started = node.now()
        result = Execute.Result()
        token = node.slot.claim("execute")
        if token is None:
            return self._end(handle, result, ResultCode.INVALID_GOAL, "a plan is running", started)
        try:
            try:
                machine = self._prepare(handle.request)
            except GoalRejectedError as error:
                node.get_logger().warning(f"Execute goal rejected: {error}")
                return self._end(handle, result, error.code, str(error), started)
            node.get_logger().info(
                f"executing a plan of {machine.program.step_count} steps, "
                f"{len(machine.program.items)} segments"
            )
            finish = self._run(handle, machine)
            progress = machine.progress()
            result.steps_completed = progress.steps_completed
            result.max_tracking_error = progress.max_tracking_error
            result.max_workspace_error = progress.max_workspace_error
            for frame, error in machine.placements:
                node.get_logger().info(f"placed {frame} {error * 1000:.1f} mm from its plan pose")
            return self._end(handle, result, finish.code, finish.message, started)
        finally:
            node.slot.release(token)

    def _prepare(self, goal: Any) -> PlanExecution:
        node, p = self.node, self.node.params
        if not node.loop.initialized:
            raise GoalRejectedError(
                "no joint state yet: the controller does not know where the robot is",
                ResultCode.STATE_LOST,
            )
        plan = plan_of(goal.plan)
        graph = node.current_scene()
        measured, _ = node.measured()
        program = compile_plan(
            plan,
            node.joints,
            graph,
            node.grippers,
            measured,
            CompileSettings(
                start_tolerance=goal.start_tolerance or p.start_tolerance,
                timing=Timing(p.speed_scale),
            ),
        )
        settings = ExecutionSettings(
            path_tolerance=goal.path_tolerance or p.path_tolerance,
            goal_tolerance=goal.goal_tolerance or p.goal_tolerance,
            goal_time=seconds(goal.goal_time_tolerance) or p.goal_time_tolerance,
            correct=not goal.disable_correction,
            correction_limit=p.correction_limit,
            correction_ramp=p.correction_ramp,
            grasp_tolerance=p.grasp_tolerance,
            drop_tolerance=p.drop_tolerance,
        )
        names = [g.end_effector for g in node.grippers.grippers]
        first = node.next_tags(len(program.items) + 1)
        return PlanExecution(program, node.joints, names, settings, first_tag=first)

    def _run(self, handle: Any, machine: PlanExecution) -> Finish:
        node = self.node
        loop = node.loop
        last_feedback = 0.0
        canceled = False
        while True:
            now = node.now()
            directives = []
            if handle.is_cancel_requested and not canceled:
                canceled = True
                directives += machine.cancel()
            status = loop.status(node.command_view)
            directives += machine.advance(now, status, self.sensing)
            for directive in directives:
                if isinstance(directive, RunSegment):
                    loop.submit(directive.segment)
                elif isinstance(directive, StopMotion):
                    loop.request_stop()
                elif isinstance(directive, CallReparent):
                    self._reparent(machine, directive)
                elif isinstance(directive, CallContacts):
                    self._contacts(machine, directive)
                elif isinstance(directive, Finish):
                    return directive
            if machine.finished is not None:
                return machine.finished
            if abs(now - last_feedback) >= FEEDBACK_PERIOD:
                last_feedback = now
                handle.publish_feedback(self._feedback(machine, status))
            time.sleep(ADVANCE_PERIOD)

    def _reparent(self, machine: PlanExecution, directive: CallReparent) -> None:
        def confirmed() -> None:
            self.node.note_reparent(directive.frame, directive.new_parent)

        request = ApplyReparent.Request(frame=directive.frame, new_parent=directive.new_parent)
        self._call_scene(machine, self.node.apply_reparent, request, confirmed)

    def _contacts(self, machine: PlanExecution, directive: CallContacts) -> None:
        change = directive.change
        request = ChangeContacts.Request(
            allow=[AllowedCollision(frame_a=a, frame_b=b) for a, b in change.allow],
            end=[AllowedCollision(frame_a=a, frame_b=b) for a, b in change.end],
        )
        self._call_scene(machine, self.node.change_contacts, request)

    @staticmethod
    def _call_scene(
        machine: PlanExecution,
        client: Any,
        request: Any,
        confirmed: Callable[[], None] | None = None,
    ) -> None:
        """Send ``request`` to the scene node; its answer (a failed call or a missing
        service: a refusal) goes to ``machine``, after ``confirmed`` on success."""
        if not client.service_is_ready():
            machine.reparent_answered(
                False, f"the scene node's {client.service_name} is not available"
            )
            return

        def done(f: Any) -> None:
            try:
                response = f.result()
            except Exception as error:  # a failed call is a refusal
                machine.reparent_answered(False, repr(error))
                return
            if response.success and confirmed is not None:
                confirmed()
            machine.reparent_answered(bool(response.success), str(response.reason))

        client.call_async(request).add_done_callback(done)

    def _feedback(self, machine: PlanExecution, status: Any) -> Execute.Feedback:
        progress = machine.progress()
        feedback = Execute.Feedback()
        feedback.step = progress.step
        feedback.step_count = machine.program.step_count
        feedback.action = progress.action
        feedback.segment = progress.segment
        feedback.tracking_error = float(status.tracking_error)
        feedback.workspace_error = float(self.node.command_view.workspace_error_norm)
        feedback.segment_progress = float(status.progress)
        return feedback

    def _end(
        self, handle: Any, result: Execute.Result, code: ResultCode, message: str, started: float
    ) -> Execute.Result:
        result.error_code = int(code)
        result.error_string = message
        result.duration = self.node.now() - started
        if code is ResultCode.SUCCESSFUL:
            handle.succeed()
            self.node.get_logger().info(f"plan executed in {result.duration:.2f} s")
        elif code is ResultCode.CANCELED:
            handle.canceled()
            self.node.get_logger().info("plan canceled: holding")
        else:
            handle.abort()
            self.node.get_logger().warning(f"plan aborted ({code.name}): {message}")
        return result
