"""The control loop's own process: the :class:`~tmkit.control.controller.Controller` on
the process's only thread, so the loop never waits for the interpreter lock of the
node's threads (DDS callbacks, publishing, actions).

It talks to the node through shared memory (:mod:`tmkit_control.shared`):

- ``state.*``: the latest joint state, written by the node's subscription callback
  under a seqlock; in sim time the node also releases ``state_ready`` per state, and
  keeps the simulation clock in ``clock.now``;
- ``command.*``: each tick's command, under a seqlock; ``command_ready`` is released
  per tick for the node's publisher thread;
- ``status.*``: the loop's status and its last command, under a seqlock;
- ``ring.*``: per-cycle timing records (:class:`~tmkit.control.statistics.LoopRing`);
- ``mail.count``: bumped by the node after each message it sends down the pipe
  (segments, stops), so the loop only reads the pipe when there is something to read;
- ``control.flags``: [stop, running].

Each tick reads, updates and writes into preallocated arrays: nothing is allocated
except on a transition (a message from the node). Messages back (how the loop is
scheduled, a failure) go up a second pipe.
"""

from __future__ import annotations

import gc
import os
import signal
import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from tmkit.control.controller import Controller, ControllerSettings, LoopStatus
from tmkit.control.joints import JointSet
from tmkit.control.statistics import LoopRing
from tmkit.control.tracker import TrackerSettings
from tmkit.scene.frame import Frame
from tmkit.scene.graph import SceneGraph
from tmkit_control.realtime import (
    hold_cpu_latency,
    pin_to_cpu,
    run_on_arrivals,
    run_wall_clock,
    try_realtime_priority,
)
from tmkit_control.shared import Layout, Seqlock, SharedArrays

#: On sim time, wall-clock seconds without a joint state, in lost timeouts, after which
#: the states count as lost whatever the simulated clock says (a killed simulation stops
#: its clock too). Generous: a lockstep simulation may be stepped slowly.
SILENT_SIMULATION = 5.0

#: Status scalars, in order, in ``status.scalars``.
STATUS_FIELDS = (
    "tag", "state", "code", "stopping", "progress", "segment_time", "tracking_error",
    "max_tracking_error", "max_workspace_error", "failed_joint", "failed_error",
    "failed_limit", "fault", "fault_age", "ticks", "initialized", "workspace_error_norm",
    "qp_failures", "qp_time", "lost",
)  # fmt: skip
STATUS_ARRAYS = ("reference", "desired", "measured", "command_p", "command_v")


def layout(n: int, ring: int) -> Layout:
    """The shared arrays for ``n`` joints and a ring of ``ring`` records."""
    f8, i8 = "float64", "int64"
    result: dict[str, tuple[tuple[int, ...], str]] = {
        "state.seq": ((1,), i8), "state.q": ((n,), f8), "state.v": ((n,), f8),
        "state.meta": ((4,), f8),  # stamp, arrival (monotonic), complete, count
        "clock.now": ((1,), f8),
        "command.seq": ((1,), i8), "command.p": ((n,), f8), "command.v": ((n,), f8),
        "status.seq": ((1,), i8), "status.scalars": ((len(STATUS_FIELDS),), f8),
        "status.workspace": ((6,), f8),
        "mail.count": ((1,), i8),
        "ring.period": ((ring,), f8), "ring.execution": ((ring,), f8),
        "ring.qp": ((ring,), f8), "ring.counter": ((1,), i8),
        "control.flags": ((2,), i8),
    }  # fmt: skip
    for name in STATUS_ARRAYS:
        result[f"status.{name}"] = ((n,), f8)
    return result


def state_lock(shared: SharedArrays) -> Seqlock:
    return Seqlock(
        shared["state.seq"], [shared["state.q"], shared["state.v"], shared["state.meta"]]
    )


def command_lock(shared: SharedArrays) -> Seqlock:
    return Seqlock(shared["command.seq"], [shared["command.p"], shared["command.v"]])


def status_lock(shared: SharedArrays) -> Seqlock:
    arrays = [shared["status.scalars"], shared["status.workspace"]]
    arrays += [shared[f"status.{name}"] for name in STATUS_ARRAYS]
    return Seqlock(shared["status.seq"], arrays)


def ring_of(shared: SharedArrays) -> LoopRing:
    return LoopRing(
        shared["ring.period"], shared["ring.execution"], shared["ring.qp"], shared["ring.counter"]
    )


@dataclass(frozen=True)
class LoopConfig:
    """What the loop's process is built from (pickled to it). The scene goes as its
    frames (a graph that has computed its variable table holds a mapping proxy, which
    does not pickle); :attr:`graph` rebuilds it."""

    frames: tuple[Frame, ...]
    root: str
    joints: JointSet
    end_effectors: tuple[str, ...]
    tracker: TrackerSettings
    controller: ControllerSettings
    period: float
    sim_time: bool
    busy_wait: float
    priority: int
    ring: int
    cpu: int = -1
    cpu_latency: int = 0

    @classmethod
    def of(cls, graph: SceneGraph, **settings: Any) -> LoopConfig:
        return cls(frames=tuple(graph.frames()), root=graph.root, **settings)

    @property
    def graph(self) -> SceneGraph:
        return SceneGraph.from_frames(self.frames, root=self.root)


class _Loop:
    def __init__(
        self, config: LoopConfig, shared: SharedArrays, inbox: Any, outbox: Any, command_ready: Any
    ) -> None:
        from tmkit.control.tracker import Tracker

        self.config = config
        self.shared = shared
        self.inbox, self.outbox, self.command_ready = inbox, outbox, command_ready
        tracker = Tracker(config.joints, config.graph, config.end_effectors, config.tracker)
        self.controller = Controller(tracker, config.controller)
        n = len(config.joints)
        self.q, self.v, self.meta = np.zeros(n), np.zeros(n), np.zeros(4)
        self._state_in = [self.q, self.v, self.meta]
        self.state = state_lock(shared)
        self.command = command_lock(shared)
        self.status = status_lock(shared)
        self.scalars = shared["status.scalars"]
        self.workspace = shared["status.workspace"]
        self.status_arrays = [shared[f"status.{name}"] for name in STATUS_ARRAYS]
        self.command_p, self.command_v = shared["command.p"], shared["command.v"]
        self.mail = shared["mail.count"]
        self.clock_now = shared["clock.now"]
        self.flags = shared["control.flags"]
        self.ring = ring_of(shared)
        self._mail_seen = 0
        self._parent = os.getppid()
        self._housekeeping = 0

    # ---------------------------------------------------------------- a tick
    def tick(self, now: float, dt: float, lead: float) -> float | None:
        if self.state.read(self._state_in) < 0 or self.meta[2] < 1.0:
            return None  # no complete joint state yet
        controller = self.controller
        if not controller.initialized:
            controller.initialize(self.q)
        age = 0.0 if self.config.sim_time else now - self.meta[1]
        return self._step(now, dt, age, lead)

    def _step(self, now: float, dt: float, age: float, lead: float) -> float:
        command = self.controller.tick(now, dt, self.q, age, lead)
        self.command.begin()
        np.copyto(self.command_p, command.positions)
        np.copyto(self.command_v, command.velocities)
        self.command.end()
        self.command_ready.release()
        self._write_status(command)
        return command.qp_time

    def clock_went_back(self) -> None:
        """Sim time went back: a running motion fails and the controller holds (see
        :meth:`~tmkit.control.controller.Controller.clock_went_back`)."""
        if self.controller.initialized:
            self.controller.clock_went_back()

    def idle(self) -> None:
        """Sim time without a new state: stale once the simulation clock moved on by the
        state timeout and none came for as long on the wall clock either; lost when no
        state came for ``SILENT_SIMULATION`` × the lost timeout on the wall clock (the
        simulation and its clock are gone: simulated time no longer tells)."""
        controller = self.controller
        if not controller.initialized or self.state.read(self._state_in) < 0:
            return
        settings = self.config.controller
        now = float(self.clock_now[0])
        age = now - float(self.meta[0])
        wall_age = time.monotonic() - float(self.meta[1])
        if age > settings.state_timeout and wall_age > settings.state_timeout:
            self._step(now, self.config.period, age, self.config.period)
        elif wall_age > SILENT_SIMULATION * settings.lost_timeout:
            self._step(now, self.config.period, wall_age, self.config.period)

    def _write_status(self, command: Any) -> None:
        status: LoopStatus = self.controller.status
        s = self.scalars
        self.status.begin()
        s[0], s[1], s[2], s[3] = status.tag, int(status.state), int(status.code), status.stopping
        s[4], s[5], s[6] = status.progress, status.segment_time, status.tracking_error
        s[7], s[8] = status.max_tracking_error, status.max_workspace_error
        s[9], s[10], s[11] = status.failed_joint, status.failed_error, status.failed_limit
        s[12], s[13], s[14] = status.fault, status.fault_age, status.ticks
        s[15], s[16] = 1.0, command.workspace_error_norm
        s[17] = self._qp_failures()
        s[18], s[19] = command.qp_time, status.lost
        np.copyto(self.workspace, command.workspace_error)
        reference, desired, measured, command_p, command_v = self.status_arrays
        np.copyto(reference, status.reference)
        np.copyto(desired, status.desired)
        np.copyto(measured, status.measured)
        np.copyto(command_p, command.positions)
        np.copyto(command_v, command.velocities)
        self.status.end()

    def _qp_failures(self) -> int:
        total = 0
        for arm in self.controller.tracker.arms:
            total += arm.qp.failures
        return total

    # ---------------------------------------------------------------- between ticks
    def between(self) -> None:
        if int(self.mail[0]) != self._mail_seen:
            self._read_mail()
        self._housekeeping += 1
        if self._housekeeping >= 1000:
            self._housekeeping = 0
            if os.getppid() != self._parent:  # the node is gone: so is the loop
                self.flags[0] = 1

    def _read_mail(self) -> None:
        self._mail_seen = int(self.mail[0])
        while self.inbox.poll():
            kind, payload = self.inbox.recv()
            if kind == "submit":
                self.controller.submit(payload)
            elif kind == "stop":
                self.controller.request_stop()

    def run(self, state_ready: Any) -> None:
        config = self.config
        if config.sim_time:
            self.outbox.send(("scheduling", "driven by joint states (sim time)"))
            meta = self.meta

            def stamp() -> float:
                self.state.read(self._state_in)
                return float(meta[0])

            gc.collect()
            gc.freeze()
            run_on_arrivals(
                lambda timeout: bool(state_ready.acquire(True, timeout)),
                stamp,
                self.tick,
                self.ring,
                self.flags,
                step=config.period,
                idle=self.idle,
                between=self.between,
                went_back=self.clock_went_back,
            )
        else:
            latency_fd, latency = hold_cpu_latency(config.cpu_latency)
            scheduling = ", ".join(
                (try_realtime_priority(config.priority), pin_to_cpu(config.cpu), latency)
            )
            self.outbox.send(("scheduling", scheduling))
            gc.collect()
            gc.freeze()
            try:
                run_wall_clock(
                    config.period,
                    self.tick,
                    self.ring,
                    self.flags,
                    busy_wait=config.busy_wait,
                    between=self.between,
                )
            finally:
                if latency_fd is not None:
                    os.close(latency_fd)


def main(
    config: LoopConfig,
    shared_name: str,
    inbox: Any,
    outbox: Any,
    command_ready: Any,
    state_ready: Any,
) -> None:
    """The loop process's entry point (started by the node with the spawn method)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the node decides when the loop ends
    shared = SharedArrays(layout(len(config.joints), config.ring), name=shared_name)
    try:
        loop = _Loop(config, shared, inbox, outbox, command_ready)
        shared["control.flags"][1] = 1
        loop.run(state_ready)
    except Exception:  # reported to the node, which holds no more and exits
        outbox.send(("failure", traceback.format_exc()))
    finally:
        shared["control.flags"][1] = 0
        shared.close()
