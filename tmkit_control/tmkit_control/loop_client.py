"""The node's side of the control loop's process (:mod:`tmkit_control.loop_process`):
starting it, handing it joint states, segments and stops, and reading its status,
commands and timing.

Every method here runs on the node's threads (callbacks, the publisher thread, the
action threads); the loop's process is never waited for, except by
:meth:`LoopClient.wait_command` on the publisher thread.
"""

from __future__ import annotations

import multiprocessing
import time
from typing import Any

import numpy as np

from tmkit.control.codes import ResultCode
from tmkit.control.controller import LoopStatus, SegmentState
from tmkit.control.segment import Segment
from tmkit.control.statistics import LoopRingReader, LoopSummary
from tmkit_control import loop_process
from tmkit_control.loop_process import STATUS_ARRAYS, STATUS_FIELDS, LoopConfig
from tmkit_control.shared import SharedArrays, copies

_INDEX = {name: i for i, name in enumerate(STATUS_FIELDS)}


class CommandView:
    """The loop's last command and workspace term, as read with the status."""

    def __init__(self, n: int) -> None:
        self.positions = np.zeros(n)
        self.velocities = np.zeros(n)
        self.workspace_error = np.zeros(6)
        self.workspace_error_norm = 0.0
        self.qp_failures = 0


class LoopClient:
    """Starts the loop's process for ``config`` and talks to it."""

    def __init__(self, config: LoopConfig) -> None:
        self.config = config
        n = len(config.joints)
        self.shared = SharedArrays(loop_process.layout(n, config.ring), create=True)
        context = multiprocessing.get_context("spawn")
        self._inbox, self._to_loop = context.Pipe(duplex=False)
        self._from_loop, outbox = context.Pipe(duplex=False)
        self._command_ready = context.Semaphore(0)
        self._state_ready = context.Semaphore(0)
        self._state = loop_process.state_lock(self.shared)
        self._command = loop_process.command_lock(self.shared)
        self._status = loop_process.status_lock(self.shared)
        self._status_out = copies(self._status.arrays)
        self._mail = self.shared["mail.count"]
        self._clock = self.shared["clock.now"]
        self._flags = self.shared["control.flags"]
        self._mail_sent = 0
        self.reader = LoopRingReader(loop_process.ring_of(self.shared), config.period)
        self.scheduling = "starting"
        self.failure: str | None = None
        self._process = context.Process(
            target=loop_process.main,
            args=(
                config,
                self.shared.name,
                self._inbox,
                outbox,
                self._command_ready,
                self._state_ready,
            ),
            name="tmkit-control-loop",
            daemon=True,
        )
        self._process.start()

    # ---------------------------------------------------------------- lifetime
    def wait_running(self, timeout: float) -> bool:
        """Whether the loop's process runs (its controller built) within ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.poll_messages()
            if self._flags[1] or self.failure or not self._process.is_alive():
                break
            time.sleep(0.01)
        self.poll_messages()
        return bool(self._flags[1]) and self.failure is None

    def poll_messages(self) -> None:
        while self._from_loop.poll():
            kind, text = self._from_loop.recv()
            if kind == "scheduling":
                self.scheduling = text
            elif kind == "failure":
                self.failure = text

    def alive(self) -> bool:
        return self._process.is_alive()

    def close(self, timeout: float = 3.0) -> None:
        self._flags[0] = 1
        self._state_ready.release()
        self._process.join(timeout)
        if self._process.is_alive():
            self._process.kill()
            self._process.join(1.0)
        self.shared.close()

    # ---------------------------------------------------------------- to the loop
    def write_state(
        self, q: np.ndarray, v: np.ndarray, stamp: float, arrival: float, complete: bool, count: int
    ) -> None:
        """The latest joint state (the node's subscription callback)."""
        lock = self._state
        q_out, v_out, meta = lock.arrays
        lock.begin()
        np.copyto(q_out, q)
        np.copyto(v_out, v)
        meta[0], meta[1], meta[2], meta[3] = stamp, arrival, 1.0 if complete else 0.0, count
        lock.end()
        if self.config.sim_time:
            self._state_ready.release()

    def set_clock(self, now: float) -> None:
        """The simulation clock (sim time only), s."""
        self._clock[0] = now

    def _send(self, message: tuple[str, Any]) -> None:
        self._to_loop.send(message)
        self._mail_sent += 1
        self._mail[0] = self._mail_sent

    def submit(self, segment: Segment) -> None:
        """Run ``segment`` from the loop's next tick on (replacing the current one)."""
        self._send(("submit", segment))

    def request_stop(self) -> None:
        """Decelerate to rest and hold (a cancel)."""
        self._send(("stop", None))

    # ---------------------------------------------------------------- from the loop
    @property
    def initialized(self) -> bool:
        return bool(
            self._status.sequence[0] > 0 and self.shared["status.scalars"][_INDEX["initialized"]]
        )

    def status(self, command: CommandView | None = None) -> LoopStatus:
        """A snapshot of the loop's status (and, into ``command``, its last command)."""
        out = self._status_out
        self._status.read(out)
        s, workspace = out[0], out[1]
        arrays = dict(zip(STATUS_ARRAYS, out[2:], strict=True))
        n = len(self.config.joints)
        status = LoopStatus(n)
        status.tag = int(s[_INDEX["tag"]])
        status.state = SegmentState(int(s[_INDEX["state"]]))
        status.code = ResultCode(int(s[_INDEX["code"]]))
        status.stopping = bool(s[_INDEX["stopping"]])
        for name in (
            "progress",
            "segment_time",
            "tracking_error",
            "max_tracking_error",
            "max_workspace_error",
            "failed_error",
            "failed_limit",
            "fault_age",
        ):
            setattr(status, name, float(s[_INDEX[name]]))
        status.failed_joint = int(s[_INDEX["failed_joint"]])
        status.fault = bool(s[_INDEX["fault"]])
        status.lost = bool(s[_INDEX["lost"]])
        status.ticks = int(s[_INDEX["ticks"]])
        status.reference[:] = arrays["reference"]
        status.desired[:] = arrays["desired"]
        status.measured[:] = arrays["measured"]
        if command is not None:
            command.positions[:] = arrays["command_p"]
            command.velocities[:] = arrays["command_v"]
            command.workspace_error[:] = workspace
            command.workspace_error_norm = float(s[_INDEX["workspace_error_norm"]])
            command.qp_failures = int(s[_INDEX["qp_failures"]])
        return status

    def wait_command(self, timeout: float) -> bool:
        """Whether the loop wrote a command within ``timeout`` s (publisher thread)."""
        return bool(self._command_ready.acquire(True, timeout))

    def read_command(self, positions: np.ndarray, velocities: np.ndarray) -> int:
        """The last command into the arrays; its sequence number (-1: torn, try again)."""
        return self._command.read([positions, velocities])

    def statistics(self) -> LoopSummary:
        return self.reader.summary()
