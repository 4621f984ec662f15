"""Executing a compiled plan: the state machine over its items, as pure logic the node
drives at a low rate (~100 Hz) with what it observes, answering with what to do.

Per item:

- a motion runs as a :class:`~tmkit.control.segment.Segment`; an approach to a grasp
  gets the workspace task that moves the end effector with the object as measured
  (the correction ``C_left = T_world_object_measured · T_world_object_planned⁻¹``), an
  approach to a release the task that puts the held object where the plan wants it
  (``C_right = T_ee_object_planned · T_ee_object_measured⁻¹``);
- a grasp closes the fingers (the approach's task still holding the end effector on
  its corrected target), waits until they come to rest, asks for the reparent, and
  waits until the grasp holds: the object, where it is measured, within
  ``grasp_tolerance`` of where the plan holds it; where it is not measured, fingers
  that stopped short of closing on nothing;
- a release opens the fingers, waits until they rest, and asks for the reparent;
- the motion right after a grasp or release keeps the offset the correction built up
  (the hand is still at the object); later motions take it back to the plan's path;
- a plain reparent only asks for it, and so does a change of the allowed contacts
  (the live scene then allows what the plan did at that point, so a plan made from it
  after a stop starts from a scene that holds the grasp's finger contacts);
  such a change does not separate an approach from its grasp or a release from the
  motion after it.

While an object is held it must stay in the hand (``drop_tolerance``). Any failure
ends the run with a result code (the controller decelerates and holds on its own for
tracking failures and lost joint states; the machine asks for a stop otherwise), and
so does a cancel once the robot is at rest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from tmkit.control.codes import ResultCode
from tmkit.control.controller import (
    CLOCK_WENT_BACK,
    CLOCK_WENT_BACK_REASON,
    LoopStatus,
    SegmentState,
)
from tmkit.control.directives import (
    CallContacts,
    CallReparent,
    Directive,
    ExecutionSettings,
    Finish,
    Phase,
    Progress,
    RunSegment,
    Sensing,
    StopMotion,
)
from tmkit.control.joints import JointSet
from tmkit.control.motion import Motion
from tmkit.control.program import (
    ApproachKind,
    ContactsItem,
    Item,
    MotionItem,
    Program,
    ReparentItem,
    ReparentKind,
)
from tmkit.control.segment import OffsetMode, Segment, WorkspaceTask
from tmkit.scene.transforms import inverse

FloatArray = npt.NDArray[np.float64]


class PlanExecution:
    """The run of ``program`` (see the module docstring). Segment tags are
    ``first_tag``, ``first_tag + 1``, ..."""

    def __init__(
        self,
        program: Program,
        joints: JointSet,
        grippers: Sequence[str],
        settings: ExecutionSettings | None = None,
        first_tag: int = 1,
    ) -> None:
        self.program = program
        self.joints = joints
        self.gripper_names = tuple(grippers)
        self.settings = settings or ExecutionSettings()
        self.phase = Phase.NEXT
        self._index = -1
        self._tag = first_tag - 1
        self._since = 0.0  # when the phase (or the fingers' rest) began
        self._resting_since: float | None = None
        self._task: WorkspaceTask | None = None
        self._held: dict[str, tuple[int, FloatArray]] = {}  # frame -> (gripper, T_ee_object)
        self._reply: tuple[bool, str] | None = None
        self._stop_code: tuple[ResultCode, str] | None = None
        self._stop_ticks: int | None = None
        self._max_tracking = 0.0
        self._max_workspace = 0.0
        self._steps_done = 0
        self.finished: Finish | None = None
        self.placements: list[tuple[str, float]] = []  # (frame, position error m) per release

    # ------------------------------------------------------------ inputs
    def reparent_answered(self, success: bool, reason: str) -> None:
        """The scene's answer to the last reparent or change of contacts asked for."""
        self._reply = (success, reason)

    def progress(self) -> Progress:
        item = self._item()
        return Progress(
            step=item.step if item else self.program.step_count,
            segment=item.segment if item else 0,
            action=item.action if item else "",
            phase=self.phase,
            steps_completed=self._steps_done,
            max_tracking_error=self._max_tracking,
            max_workspace_error=self._max_workspace,
        )

    def cancel(self) -> list[Directive]:
        return self._stop(ResultCode.CANCELED, "canceled: the robot stopped and holds")

    # ------------------------------------------------------------ the machine
    def advance(self, now: float, status: LoopStatus, sensing: Sensing) -> list[Directive]:
        """What to do now, given the loop's status and the measurements."""
        if self.phase is Phase.DONE:
            return []
        self._account(status)
        if self.phase is Phase.STOPPING:
            # Done once the loop has seen the stop (two ticks later) and is at rest.
            if self._stop_ticks is None:
                self._stop_ticks = status.ticks
            if status.ticks >= self._stop_ticks + 2 and not status.stopping:
                code, message = self._stop_code or (ResultCode.CANCELED, "canceled")
                return [self._finish(code, message)]
            return []
        if status.lost and self.phase is not Phase.MOVING:
            return self._fail(ResultCode.STATE_LOST, _stale(status))
        dropped = self._check_held(sensing)
        if dropped:
            return dropped
        if self.phase is Phase.NEXT:
            return self._next(now, sensing)
        item = self._item()
        if isinstance(item, MotionItem) or self.phase is Phase.FINGERS:
            return self._watch_segment(now, status, sensing)
        if isinstance(item, ReparentItem):
            return self._reparent_phase(now, item, sensing)
        if isinstance(item, ContactsItem):
            return self._contacts_phase(now, sensing)
        return []

    def _item(self) -> Item | None:
        items = self.program.items
        return items[self._index] if 0 <= self._index < len(items) else None

    def _account(self, status: LoopStatus) -> None:
        if status.tag == self._tag:
            self._max_tracking = max(self._max_tracking, status.max_tracking_error)
            self._max_workspace = max(self._max_workspace, status.max_workspace_error)

    def _next(self, now: float, sensing: Sensing) -> list[Directive]:
        previous = self._item()
        self._index += 1
        item = self._item()
        if previous is not None and (item is None or item.step != previous.step):
            self._steps_done = previous.step + 1
        if item is None:
            self._steps_done = self.program.step_count
            return [self._finish(ResultCode.SUCCESSFUL, "")]
        self._since, self._resting_since, self._reply = now, None, None
        if isinstance(item, MotionItem):
            return self._start_motion(item, sensing)
        if isinstance(item, ContactsItem):
            self.phase = Phase.CONTACTS
            return [CallContacts(item.change)]
        if item.finger_motion is not None:
            self.phase = Phase.FINGERS
            task = self._task
            held = None if task is None else WorkspaceTask(task.arm, task.C_left, task.C_right, 0.0)
            arm = item.gripper or 0
            return [self._run(item.finger_motion, held, arm, math.inf, math.inf)]
        self.phase = Phase.REPARENTING
        return [CallReparent(item.frame, item.new_parent)]

    def _start_motion(self, item: MotionItem, sensing: Sensing) -> list[Directive]:
        s = self.settings
        self.phase = Phase.MOVING
        self._task = None
        approach = item.approach
        if approach is not None and s.correct:
            C_left, C_right = np.eye(4), np.eye(4)
            if approach.kind is ApproachKind.GRASP:
                measured = sensing.object_pose(approach.frame)
                if measured is not None:
                    C_left = measured @ inverse(approach.T_world_object)
                    off = float(np.linalg.norm(C_left[:3, 3]))
                    if off > s.correction_limit:
                        return self._fail(
                            ResultCode.GRASP_FAILED,
                            f"{approach.frame} is {off * 100:.1f} cm from where the plan "
                            f"assumed it, beyond the correction limit "
                            f"{s.correction_limit * 100:.1f} cm",
                        )
            else:
                held = self._held.get(approach.frame)
                measured = sensing.object_pose(approach.frame)
                if held is not None and measured is not None:
                    # How the hand holds it now (it may have shifted since the grasp).
                    in_hand = inverse(sensing.end_effector_pose(held[0])) @ measured
                    C_right = approach.T_ee_object @ inverse(in_hand)
                elif held is not None:
                    C_right = approach.T_ee_object @ inverse(held[1])
            self._task = WorkspaceTask(approach.gripper, C_left, C_right, s.correction_ramp)
        # Right after a grasp or release the hand is still at the object: keep the
        # correction's offset there; later motions take it back to the plan.
        items, k = self.program.items, self._index - 1
        while k >= 0 and isinstance(items[k], ContactsItem):
            k -= 1
        previous = items[k] if k >= 0 else None
        after_gripper = (
            isinstance(previous, ReparentItem) and previous.kind is not ReparentKind.PLAIN
        )
        offset = OffsetMode.HOLD if after_gripper else OffsetMode.DECAY
        return [
            self._run(item.motion, self._task, item.arm, s.path_tolerance, s.goal_tolerance, offset)
        ]

    def _run(
        self,
        motion: Motion,
        task: WorkspaceTask | None,
        arm: int,
        path: float,
        goal: float,
        offset: OffsetMode = OffsetMode.DECAY,
    ) -> RunSegment:
        self._tag += 1
        offset = OffsetMode.FREE if task is not None else offset
        goal_time = self.settings.goal_time if math.isfinite(goal) else math.inf
        segment = Segment(
            motion, np.array([path]), np.array([goal]), goal_time, offset, task, arm, self._tag
        )
        return RunSegment(segment)

    def _watch_segment(self, now: float, status: LoopStatus, sensing: Sensing) -> list[Directive]:
        if status.tag != self._tag or status.state is SegmentState.RUNNING:
            return []
        if status.state is SegmentState.SUCCEEDED:
            if self.phase is Phase.FINGERS:
                self.phase, self._since = Phase.SETTLING, now
                return []
            self.phase = Phase.NEXT
            return self._next(now, sensing)
        return self._fail(status.code, self._describe_failure(status))

    def _reparent_phase(self, now: float, item: ReparentItem, sensing: Sensing) -> list[Directive]:
        if self.phase is Phase.SETTLING:
            return self._settle(now, item, sensing)
        if self.phase is Phase.REPARENTING:
            waiting = self._scene_answer(
                now,
                f"the reparent of {item.frame}",
                f"to reparent {item.frame} under {item.new_parent}",
            )
            if waiting is not None:
                return waiting
            self._since = now
            if item.kind is ReparentKind.GRASP:
                self.phase = Phase.CHECKING
                return self._check_grasp(now, item, sensing)
            if item.kind is ReparentKind.RELEASE:
                self._released(item, sensing)
            self.phase = Phase.NEXT
            return self._next(now, sensing)
        if self.phase is Phase.CHECKING:
            return self._check_grasp(now, item, sensing)
        return []

    def _contacts_phase(self, now: float, sensing: Sensing) -> list[Directive]:
        what = "the change of the allowed contacts"
        waiting = self._scene_answer(now, what, what)
        if waiting is not None:
            return waiting
        self.phase = Phase.NEXT
        return self._next(now, sensing)

    def _scene_answer(self, now: float, asked: str, refused: str) -> list[Directive] | None:
        """``None`` once the scene has accepted what was asked; else what to do meanwhile
        (nothing while waiting, a failure on a refusal or after ``reparent_timeout``)."""
        if self._reply is None:
            if now - self._since > self.settings.reparent_timeout:
                return self._fail(
                    ResultCode.REPARENT_REJECTED,
                    f"the scene did not answer {asked} within {self.settings.reparent_timeout:g} s",
                )
            return []
        success, reason = self._reply
        if not success:
            return self._fail(
                ResultCode.REPARENT_REJECTED, f"the scene refused {refused}: {reason}"
            )
        return None

    def _settle(self, now: float, item: ReparentItem, sensing: Sensing) -> list[Directive]:
        s = self.settings
        gripper = item.gripper or 0
        position, velocity = sensing.finger(gripper)
        if abs(velocity) > s.settle_velocity:
            self._resting_since = None
        elif self._resting_since is None:
            self._resting_since = now
        if self._resting_since is not None and now - self._resting_since >= s.settle_time:
            if item.kind is ReparentKind.GRASP and sensing.object_pose(item.frame) is None:
                closed = item.finger_motion.end[0] if item.finger_motion is not None else position
                if abs(position - closed) < s.finger_gap:
                    return self._fail(
                        ResultCode.GRASP_FAILED,
                        f"the {self.gripper_names[gripper]} gripper closed on nothing: "
                        f"its fingers reached {position:.4g} (closed is {closed:.4g})",
                    )
            self.phase, self._since = Phase.REPARENTING, now
            return [CallReparent(item.frame, item.new_parent)]
        if now - self._since > s.grasp_timeout:
            return self._fail(
                ResultCode.GRASP_FAILED,
                f"the {self.gripper_names[gripper]} gripper's fingers did not come to rest "
                f"within {s.grasp_timeout:g} s (moving at {abs(velocity):.3g})",
            )
        return []

    def _check_grasp(self, now: float, item: ReparentItem, sensing: Sensing) -> list[Directive]:
        gripper = item.gripper or 0
        measured = sensing.object_pose(item.frame)
        T_ee_planned = item.T_ee_object if item.T_ee_object is not None else np.eye(4)
        if measured is None:  # not measured: the fingers' check was all there is
            self._held[item.frame] = (gripper, T_ee_planned)
            self.phase = Phase.NEXT
            return self._next(now, sensing)
        T_ee_object = inverse(sensing.end_effector_pose(gripper)) @ measured
        off = float(np.linalg.norm(T_ee_object[:3, 3] - T_ee_planned[:3, 3]))
        if off <= self.settings.grasp_tolerance:
            self._held[item.frame] = (gripper, T_ee_object)
            self.phase = Phase.NEXT
            return self._next(now, sensing)
        if now - self._since > self.settings.object_timeout:
            return self._fail(
                ResultCode.GRASP_FAILED,
                f"the grasp of {item.frame} missed: it is {off * 100:.1f} cm from where the "
                f"{self.gripper_names[gripper]} gripper should hold it "
                f"(tolerance {self.settings.grasp_tolerance * 100:.1f} cm)",
            )
        return []

    def _released(self, item: ReparentItem, sensing: Sensing) -> None:
        self._held.pop(item.frame, None)
        measured = sensing.object_pose(item.frame)
        if measured is not None and item.T_world_object is not None:
            error = float(np.linalg.norm(measured[:3, 3] - item.T_world_object[:3, 3]))
            self.placements.append((item.frame, error))

    def _check_held(self, sensing: Sensing) -> list[Directive]:
        for frame, (gripper, T_ee_object) in self._held.items():
            measured = sensing.object_pose(frame)
            if measured is None:
                continue
            now_in_hand = inverse(sensing.end_effector_pose(gripper)) @ measured
            drift = float(np.linalg.norm(now_in_hand[:3, 3] - T_ee_object[:3, 3]))
            if drift > self.settings.drop_tolerance:
                return self._fail(
                    ResultCode.GRASP_FAILED,
                    f"{frame} fell out of the {self.gripper_names[gripper]} gripper "
                    f"({drift * 100:.1f} cm from where it was held)",
                )
        return []

    def _describe_failure(self, status: LoopStatus) -> str:
        code = status.code
        if code is ResultCode.STATE_LOST:
            return _stale(status)
        if code is ResultCode.CANCELED:
            return "canceled"
        joint = self.joints.names[status.failed_joint] if status.failed_joint >= 0 else "?"
        if code is ResultCode.PATH_TOLERANCE_VIOLATED:
            limit = "path tolerance"
        else:
            limit = f"goal tolerance {self.settings.goal_time:g} s after the segment's end"
        return (
            f"joint {joint}: tracking error {status.failed_error:.4g} above the {limit} "
            f"{status.failed_limit:.4g} (at {status.segment_time:.3f} s into the segment)"
        )

    # ------------------------------------------------------------ endings
    def _stop(self, code: ResultCode, message: str) -> list[Directive]:
        if self.phase in (Phase.DONE, Phase.STOPPING):
            return []
        self.phase, self._stop_code = Phase.STOPPING, (code, message)
        return [StopMotion()]

    def _fail(self, code: ResultCode, message: str) -> list[Directive]:
        return self._stop(code, message)

    def _finish(self, code: ResultCode, message: str) -> Finish:
        self.phase = Phase.DONE
        self.finished = Finish(code, message)
        return self.finished


def _stale(status: LoopStatus) -> str:
    if status.fault_age == CLOCK_WENT_BACK:
        return f"{CLOCK_WENT_BACK_REASON}: the controller stopped the motion and holds position"
    return (
        f"joint states stopped arriving (none for {status.fault_age * 1000:.1f} ms): "
        "the controller stopped the motion and holds position"
    )
