"""The control loop's timing: absolute deadlines on the monotonic clock, sleep to just
before each deadline and busy-wait the rest, read → update → write, as ros2_control's
loop does; SCHED_FIFO where the system allows it (silently not, where it does not).

In sim time (``use_sim_time``, e.g. a lockstep simulation) the loop is instead driven
by joint-state arrivals: each new state is one tick, at the state's stamp, ahead by
the simulation's step. When no state comes, ``idle`` is called every ``poll`` s (to
notice lost states: none for ``state_timeout`` while the simulation clock moved on).

These run on the loop process's only thread (:mod:`tmkit_control.loop_process`); the
body of a tick is ``tick(now, dt, lead) -> QP time or None`` and the loop records each
cycle's period and execution time.
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Callable

import numpy as np

from tmkit.control.deadline import DeadlineSchedule
from tmkit.control.statistics import LoopRing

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


def pin_to_cpu(cpu: int) -> str:
    """Run the calling process on CPU ``cpu`` only (``cpu < 0``: wherever the system puts
    it); what it got."""
    if cpu < 0 or not hasattr(os, "sched_setaffinity"):
        return "any CPU"
    try:
        os.sched_setaffinity(0, {cpu})
    except (OSError, ValueError) as error:
        return f"any CPU (CPU {cpu} refused: {getattr(error, 'strerror', None) or error})"
    return f"CPU {cpu}"


def hold_cpu_latency(microseconds: int) -> tuple[int | None, str]:
    """Ask the kernel's power management (PM QoS, ``/dev/cpu_dma_latency``) to keep every
    CPU's wake-up latency at most ``microseconds`` µs while the returned descriptor is
    open, as cyclictest does (``microseconds < 0``: do not ask). With 0 an idle CPU polls
    instead of halting, which on a virtual machine spares the loop the hypervisor's
    wake-up (measured here: an empty 1 kHz loop overran 1.7 % of its periods with the
    other core busy, 0.2 % with the latency held). The descriptor, or None; what it got."""
    if microseconds < 0:
        return None, "CPU wake-up latency not requested"
    try:
        fd = os.open("/dev/cpu_dma_latency", os.O_WRONLY)
    except OSError as error:
        return None, f"CPU wake-up latency not held ({error.strerror or error})"
    try:
        os.write(fd, struct.pack("i", microseconds))
    except OSError as error:
        os.close(fd)
        return None, f"CPU wake-up latency not held ({error.strerror or error})"
    return fd, f"CPU wake-up latency ≤ {microseconds} µs"


def run_wall_clock(
    period: float,
    tick: TickFn,
    ring: LoopRing,
    stop: np.ndarray,
    *,
    busy_wait: float,
    between: Callable[[], None],
) -> None:
    """Tick every ``period`` s until ``stop[0]`` is set; ``between`` runs after each
    tick's record (the loop's housekeeping: messages, the parent's health)."""
    clock, sleep = time.monotonic, time.sleep
    schedule = DeadlineSchedule(period, clock())
    previous = clock()
    while not stop[0]:
        pause = schedule.sleep_time(clock(), busy_wait)
        if pause > 0.0:
            sleep(pause)
        deadline = schedule.deadline
        while clock() < deadline:
            pass
        now = clock()
        elapsed = now - previous
        qp = tick(now, min(max(elapsed, 0.1 * period), 10.0 * period), period)
        finished = clock()
        if qp is not None:
            ring.record(elapsed, finished - now, qp)
        previous = now
        between()
        schedule.advance(clock())


def run_on_arrivals(
    wait: Callable[[float], bool],
    stamp: Callable[[], float],
    tick: TickFn,
    ring: LoopRing,
    stop: np.ndarray,
    *,
    step: float,
    idle: Callable[[], None],
    between: Callable[[], None],
    went_back: Callable[[], None],
    poll: float = 0.005,
) -> None:
    """Tick once per new joint state (``wait(timeout)`` returns whether one came; its
    stamp is ``stamp()``), until ``stop[0]`` is set; ``went_back`` is called before the
    first tick of a state stamped earlier than the one before (the simulation was
    restarted or reset)."""
    clock = time.monotonic
    last_stamp = -1.0
    previous = clock()
    while not stop[0]:
        arrived = wait(poll)
        between()
        if not arrived:
            idle()
            continue
        current = stamp()
        if current == last_stamp:
            continue  # the same state again
        if current < last_stamp:
            last_stamp = -1.0  # time went back (a reset or restarted simulation): anew
            went_back()
        dt = step if last_stamp < 0.0 else min(current - last_stamp, 10.0 * step)
        last_stamp = current
        now = clock()
        qp = tick(current, max(dt, 1e-6), step)
        if qp is not None:
            ring.record(now - previous, clock() - now, qp)
        previous = now
