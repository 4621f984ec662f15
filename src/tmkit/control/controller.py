"""The body of the control loop: one :meth:`Controller.tick` per period, in the manner of
ros2_control's controller update (read → update → write).

Each tick takes the measured joint state and its age and returns the command for the
end of the tick. In between it

- activates a segment handed over by :meth:`Controller.submit` (at the tick
  boundary: the mailbox is the only thing shared with other threads, under a lock
  held for a few assignments);
- pauses when the joint state is older than ``state_timeout`` (a fault, reported):
  the segment's clock slows to a stop within ``pause_time`` so the reference holds on
  the path, and speeds up again when states return; a fault that lasts past
  ``lost_timeout`` ends a running segment (``STATE_LOST``) and holds;
- evaluates the segment's motion at the end of the tick into the joint reference
  (joints not in the motion keep their reference: they hold);
- checks the tracking error (where the previous tick aimed minus the measured
  position) of the motion's joints: against the path tolerance while the motion runs,
  against the goal tolerance after its end, for at most ``goal_time``;
- on a violation, a fault or a stop request, decelerates within the acceleration
  limits to rest and holds there;
- runs the :class:`~tmkit.control.tracker.Tracker`.

What happened is in :attr:`Controller.status` (a :class:`LoopStatus` the loop
overwrites; other threads read it at a lower rate). Nothing is allocated in a tick
that changes no state; a transition (a segment starting or ending) sets a few fields.
"""

from __future__ import annotations

import enum
import threading
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.control.codes import ResultCode
from tmkit.control.errors import ControlError
from tmkit.control.segment import OffsetMode, Segment, smoothstep
from tmkit.control.tracker import Command, TickInput, Tracker

FloatArray = npt.NDArray[np.float64]


class SegmentState(enum.IntEnum):
    IDLE = 0  # no segment since the start (or since a stop): holding
    RUNNING = 1  # the motion runs, or its end is awaited within the goal time
    SUCCEEDED = 2  # within the goal tolerance at the end: holding its end
    FAILED = 3  # a tolerance or the joint state failed: stopped and holding
    CANCELED = 4  # stopped on request: holding


@dataclass(frozen=True)
class ControllerSettings:
    """``state_timeout`` s without a joint state before the segment pauses (a fault);
    ``lost_timeout`` s before a paused segment fails (``STATE_LOST``); ``pause_time`` s
    for the segment's clock to slow from full speed to a stop (and back); ``rest_velocity``
    (rad/s) below which a stopping robot counts as at rest."""

    state_timeout: float = 0.020
    lost_timeout: float = 1.0
    pause_time: float = 0.2
    rest_velocity: float = 1e-3

    def __post_init__(self) -> None:
        values = (self.state_timeout, self.lost_timeout, self.pause_time, self.rest_velocity)
        if not all(v > 0.0 for v in values):
            raise ControlError(
                "state_timeout, lost_timeout, pause_time and rest_velocity must be above 0, "
                f"got {values}"
            )
        if self.lost_timeout < self.state_timeout:
            raise ControlError(
                f"lost_timeout ({self.lost_timeout} s) is below state_timeout "
                f"({self.state_timeout} s)"
            )


#: :attr:`LoopStatus.fault_age` of a segment that failed because the loop's clock went
#: back (on simulated time: the simulation was restarted or reset).
CLOCK_WENT_BACK = -1.0
#: Why such a segment failed, as the results say it.
CLOCK_WENT_BACK_REASON = "the simulation's clock went back (it was restarted or reset)"


class LoopStatus:
    """Written by the loop each tick; read by other threads (values, not locks: each
    field is one reference assignment). Errors in rad or m, times in s."""

    def __init__(self, n: int) -> None:
        self.tag = 0  # the tag of the current (or last) segment
        self.state = SegmentState.IDLE
        self.code = ResultCode.SUCCESSFUL  # why the last segment ended
        self.stopping = False  # decelerating (after a failure, a fault or a cancel)
        self.progress = 0.0
        self.segment_time = 0.0  # s since the segment started
        self.tracking_error = 0.0  # max over the motion's joints, this tick
        self.max_tracking_error = 0.0  # over the segment
        self.max_workspace_error = 0.0  # over the segment
        self.failed_joint = -1  # joint-set index of the violation, or -1
        self.failed_error = 0.0
        self.failed_limit = 0.0
        self.fault = False  # joint state older than state_timeout: the segment pauses
        # The state's age in the latest faulty tick; CLOCK_WENT_BACK when a segment
        # failed because the loop's clock went back.
        self.fault_age = 0.0
        self.lost = False  # older than lost_timeout: a running segment failed
        self.ticks = 0
        self.reference = np.zeros(n)  # joint reference at the end of the last tick
        # Where the last tick wanted the joints to be at its own time (the reference with
        # the correction's offset, as the tolerances see it) and what was measured then.
        self.desired = np.zeros(n)
        self.measured = np.zeros(n)


class Controller:
    """The tick of the control loop over ``tracker``'s joints (see the module docstring)."""

    def __init__(self, tracker: Tracker, settings: ControllerSettings | None = None) -> None:
        self.tracker = tracker
        self.settings = settings or ControllerSettings()
        n = len(tracker.joints)
        self.status = LoopStatus(n)
        self._input = TickInput(n)
        self._offset_start = np.zeros(n)
        self._error = np.zeros(n)
        self._segment: Segment | None = None
        self._tau = 0.0  # the segment's own clock: s of its motion done
        self._rate = 1.0  # how fast that clock runs (0 while paused)
        self._last_now = 0.0
        self._running = False
        self._stopping = False
        self._initialized = False
        self._lock = threading.Lock()
        self._pending: Segment | None = None
        self._stop_requested = False

    @property
    def initialized(self) -> bool:
        return self._initialized

    # ------------------------------------------------------------ other threads
    def submit(self, segment: Segment) -> None:
        """Run ``segment`` from the next tick on (replacing the current one)."""
        if len(segment.motion.indices) and int(np.max(segment.motion.indices)) >= len(
            self.tracker.joints
        ):
            raise ControlError("the segment's joints are not the controller's")
        with self._lock:
            self._pending = segment
            self._stop_requested = False

    def request_stop(self) -> None:
        """Decelerate to rest and hold (a cancel): the segment ends ``CANCELED``."""
        with self._lock:
            self._pending = None
            self._stop_requested = True

    # ------------------------------------------------------------ the loop
    def clock_went_back(self) -> None:
        """The loop's clock went back (on simulated time: a restarted or reset
        simulation, whose state is no longer the one the motion ran from): a running
        segment fails (``STATE_LOST``, with ``fault_age`` :data:`CLOCK_WENT_BACK`) and
        the controller decelerates to rest and holds. Called between ticks, on the
        loop's thread."""
        if self._running:
            self.status.fault_age = CLOCK_WENT_BACK
            self._end(SegmentState.FAILED, ResultCode.STATE_LOST)
            self._begin_stop()

    def initialize(self, q: FloatArray) -> None:
        """Hold at the measured ``q`` (the first joint state)."""
        self.tracker.reset(q)
        np.copyto(self._input.q_ref, self.tracker.command.positions)
        self._input.offset.fill(0.0)
        np.copyto(self.status.reference, self._input.q_ref)
        np.copyto(self.status.desired, self._input.q_ref)
        np.copyto(self.status.measured, q)
        self._initialized = True

    def tick(
        self, now: float, dt: float, q: FloatArray, state_age: float, lead: float | None = None
    ) -> Command:
        """One tick at ``now`` (s, the loop's clock) given the measured positions ``q``
        that are ``state_age`` s old: the command for ``now + lead`` (default ``dt``),
        ``dt`` after the previous command's time (the time the tracker integrates:
        a late tick may move the command farther)."""
        if not self._initialized:
            raise ControlError("the controller ticks before its first joint state")
        status, inp = self.status, self._input
        status.ticks += 1
        np.copyto(status.desired, self.tracker.command.desired)
        np.copyto(status.measured, q)
        self._mailbox(now)
        self._check_state(state_age)
        segment = self._segment
        if segment is not None:
            self._advance_clock(now, status.fault)
            t = self._tau + (dt if lead is None else lead) * self._rate
            motion = segment.motion
            motion.evaluate(t, inp.q_ref, inp.v_ref)
            if self._rate < 1.0:
                np.multiply(inp.v_ref, self._rate, out=inp.v_ref)
            progress = motion.progress(t)
            status.progress = progress
            status.segment_time = self._tau
            if self._running and not status.fault and self._rate == 1.0:
                self._check_tolerances(segment, q, self._tau)
            if segment.offset is OffsetMode.FREE:
                inp.free_offset = True
            elif segment.offset is OffsetMode.HOLD:
                inp.free_offset = False
                np.copyto(inp.offset, self._offset_start)
            else:
                inp.free_offset = False
                np.multiply(self._offset_start, 1.0 - smoothstep(progress), out=inp.offset)
            inp.task = segment.task
            inp.blend = 0.0 if segment.task is None else segment.task.blend(progress)
            inp.arm = segment.arm
        inp.stop = self._stopping
        command = self.tracker.step(inp, dt)
        if segment is not None and segment.task is not None:
            status.max_workspace_error = max(
                status.max_workspace_error, command.workspace_error_norm
            )
        if self._stopping and self._at_rest(command):
            self._hold_here()
        np.copyto(status.reference, inp.q_ref)
        return command

    # ------------------------------------------------------------ parts of a tick
    def _mailbox(self, now: float) -> None:
        with self._lock:
            segment, self._pending = self._pending, None
            stop, self._stop_requested = self._stop_requested, False
        status = self.status
        if segment is not None:
            self._segment = segment
            self._tau, self._rate, self._last_now = 0.0, 1.0, now
            self._running, self._stopping = True, False
            command = self.tracker.command
            np.subtract(command.positions, self._input.q_ref, out=self._offset_start)
            status.tag, status.state, status.code = (
                segment.tag,
                SegmentState.RUNNING,
                ResultCode.SUCCESSFUL,
            )
            status.progress = status.max_tracking_error = status.max_workspace_error = 0.0
            status.failed_joint = -1
        if stop:
            if self._running:
                self._end(SegmentState.CANCELED, ResultCode.CANCELED)
            self._begin_stop()

    def _check_state(self, age: float) -> None:
        status = self.status
        if age > self.settings.state_timeout:
            status.fault, status.fault_age = True, age
            if age > self.settings.lost_timeout and not status.lost:
                status.lost = True
                if self._running:
                    self._end(SegmentState.FAILED, ResultCode.STATE_LOST)
                self._begin_stop()
        elif status.fault:
            status.fault = status.lost = False

    def _advance_clock(self, now: float, paused: bool) -> None:
        """Move the segment's clock on by the time since the last tick at its rate, and
        ramp the rate towards 0 (``paused``) or 1 over ``pause_time``."""
        step = max(now - self._last_now, 0.0)
        self._last_now = now
        self._tau += self._rate * step
        change = step / self.settings.pause_time
        if paused:
            self._rate = max(self._rate - change, 0.0)
        elif self._rate < 1.0:
            self._rate = min(self._rate + change, 1.0)

    def _check_tolerances(self, segment: Segment, q: FloatArray, t: float) -> None:
        status, motion = self.status, segment.motion
        errors = segment.errors
        desired = self.tracker.command.desired  # where the previous tick aimed
        np.subtract(desired, q, out=self._error)
        np.abs(self._error, out=self._error)
        np.take(self._error, motion.indices, out=errors, mode="clip")
        worst = float(errors.max()) if len(errors) else 0.0
        status.tracking_error = worst
        status.max_tracking_error = max(status.max_tracking_error, worst)
        if t <= motion.duration:
            if self._exceeds(segment, segment.path_tolerance):
                self._end(SegmentState.FAILED, ResultCode.PATH_TOLERANCE_VIOLATED)
                self._begin_stop()
        elif not self._exceeds(segment, segment.goal_tolerance, record=False):
            self._end(SegmentState.SUCCEEDED, ResultCode.SUCCESSFUL)
        elif t > motion.duration + segment.goal_time:
            self._exceeds(segment, segment.goal_tolerance)
            self._end(SegmentState.FAILED, ResultCode.GOAL_TOLERANCE_VIOLATED)
            self._begin_stop()

    def _exceeds(self, segment: Segment, limits: FloatArray, record: bool = True) -> bool:
        """Whether an error is above its limit (recording the worst one if so)."""
        margins = segment.margins
        if not len(margins):
            return False
        np.subtract(segment.errors, limits, out=margins)
        j = int(margins.argmax())
        if not margins[j] > 0.0:
            return False
        if record:
            self.status.failed_joint = int(segment.motion.indices[j])
            self.status.failed_error = float(segment.errors[j])
            self.status.failed_limit = float(limits[j])
        return True

    def _end(self, state: SegmentState, code: ResultCode) -> None:
        self._running = False
        self.status.state, self.status.code = state, code

    def _begin_stop(self) -> None:
        self._stopping = True
        self.status.stopping = True

    def _at_rest(self, command: Command) -> bool:
        np.abs(command.velocities, out=self._error)
        return float(self._error.max()) <= self.settings.rest_velocity

    def _hold_here(self) -> None:
        """Stopped: hold the command where it came to rest (the segment is dropped)."""
        self._stopping = False
        self.status.stopping = False
        self._segment = None
        inp = self._input
        np.copyto(inp.q_ref, self.tracker.command.positions)
        inp.v_ref.fill(0.0)
        inp.offset.fill(0.0)
        inp.free_offset = False
        inp.task = None
        inp.blend = 0.0
        if self.status.state is SegmentState.RUNNING:
            self.status.state = SegmentState.IDLE
