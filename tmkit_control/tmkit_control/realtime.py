"""The control loop's thread: absolute deadlines on the monotonic clock, sleep to just
before each deadline and busy-wait the rest, read → update → write, as ros2_control's
loop does; SCHED_FIFO where the system allows it (silently not, where it does not).

In sim time (``use_sim_time``, e.g. a lockstep simulation) the loop is instead driven
by joint-state arrivals: each new state is one tick, at the state's stamp, ahead by
the simulation's step. States are lost when none has come for ``state_timeout`` while
the simulation clock moved on by as much (a stopped lockstep simulation is no fault:
its time stands still too).

The body of a tick is ``tick(now, dt) -> None`` given by the node; the thread records
the period and execution time of each cycle into the loop statistics.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

from tmkit.control.deadline import DeadlineSchedule
from tmkit.control.statistics import LoopStatistics

#: tick(now, dt, lead) -> QP time of the tick (s), or None when nothing ran: the command
#: for ``now + lead``, ``dt`` after the previous command's time.
TickFn = Callable[[float, float, float], float | None]


def try_realtime_priority(priority: int) -> str:
    """Ask for SCHED_FIFO at ``priority`` for the calling thread; what it got."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        return "SCHED_OTHER (real-time priority not requested)"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as error:
        return f"SCHED_OTHER (SCHED_FIFO {priority} refused: {error.strerror or error})"
    return f"SCHED_FIFO {priority}"


class WallClockLoop:
    """Ticks every ``period`` s on its own thread until :meth:`stop`."""

    def __init__(
        self,
        period: float,
        tick: TickFn,
        statistics: LoopStatistics,
        *,
        busy_wait: float = 5e-5,
        priority: int = 0,
        name: str = "control-loop",
    ) -> None:
        self.period = period
        self._tick = tick
        self._statistics = statistics
        self._busy_wait = busy_wait
        self._priority = priority
        self._running = False
        self.scheduling = "not started"
        self.failure: str | None = None
        self._started = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._running = True
        self._thread.start()
        self._started.wait(2.0)

    def stop(self, timeout: float = 2.0) -> None:
        self._running = False
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _run(self) -> None:
        self.scheduling = try_realtime_priority(self._priority)
        self._started.set()
        clock, sleep = time.monotonic, time.sleep
        period, busy, record = self.period, self._busy_wait, self._statistics.record
        schedule = DeadlineSchedule(period, clock())
        previous = clock()
        try:
            while self._running:
                pause = schedule.sleep_time(clock(), busy)
                if pause > 0.0:
                    sleep(pause)
                deadline = schedule.deadline
                while clock() < deadline:
                    pass
                now = clock()
                elapsed = now - previous
                qp = self._tick(now, min(max(elapsed, 0.1 * period), 10.0 * period), period)
                finished = clock()
                if qp is not None:
                    record(elapsed, finished - now, qp)
                previous = now
                schedule.advance(finished)
        except Exception as error:  # the node reports it and holds no more
            self.failure = repr(error)


class ArrivalLoop:
    """Ticks once per joint-state arrival (sim time), on its own thread."""

    def __init__(
        self,
        arrived: threading.Event,
        stamp: Callable[[], float],
        tick: TickFn,
        statistics: LoopStatistics,
        *,
        step: float,
        idle_tick: Callable[[], None],
        poll: float = 0.005,
        priority: int = 0,
        name: str = "control-loop",
    ) -> None:
        self._arrived = arrived
        self._stamp = stamp
        self._tick = tick
        self._statistics = statistics
        self._step = step
        self._idle_tick = idle_tick
        self._poll = poll
        self._priority = priority
        self._running = False
        self.scheduling = "driven by joint states (sim time)"
        self.failure: str | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._running = True
        self._thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        self._running = False
        self._arrived.set()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _run(self) -> None:
        if self._priority > 0:
            scheduling = try_realtime_priority(self._priority)
            self.scheduling = f"driven by joint states (sim time); {scheduling}"
        clock = time.monotonic
        last_stamp = None
        previous = clock()
        try:
            while self._running:
                if not self._arrived.wait(self._poll):
                    self._idle_tick()  # no state for a while: check for a fault
                    continue
                self._arrived.clear()
                if not self._running:
                    break
                stamp = self._stamp()
                if last_stamp is not None and stamp <= last_stamp:
                    continue  # the same state again (or time went back: a reset)
                dt = self._step if last_stamp is None else min(stamp - last_stamp, 10 * self._step)
                last_stamp = stamp
                now = clock()
                qp = self._tick(stamp, max(dt, 1e-6), self._step)
                if qp is not None:
                    self._statistics.record(now - previous, clock() - now, qp)
                previous = now
        except Exception as error:
            self.failure = repr(error)
