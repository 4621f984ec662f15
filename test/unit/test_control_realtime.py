"""The loop driven by joint-state arrivals (sim time): one tick per new stamp at that
stamp, repeated stamps skipped, silence handed to ``idle``, and a stamp earlier than the
last (a restarted or reset simulation) reported through ``went_back`` before its tick,
with the step starting over."""

from __future__ import annotations

import numpy as np

from tmkit.control.statistics import LoopRing

STEP = 0.001


def run(stamps: list[float | None]) -> tuple[list[tuple[float, float]], list[str]]:
    """Drive run_on_arrivals through ``stamps`` (None: no state came in that wait);
    the ticks (now, dt) and the order of the calls."""
    from tmkit_control.realtime import run_on_arrivals

    pending = list(stamps)
    ticks: list[tuple[float, float]] = []
    calls: list[str] = []
    stop = np.zeros(1)
    current = [0.0]

    def wait(timeout: float) -> bool:
        if not pending:
            stop[0] = 1.0
            return False
        value = pending.pop(0)
        if value is None:
            return False
        current[0] = value
        return True

    def tick(now: float, dt: float, lead: float) -> float:
        ticks.append((now, dt))
        calls.append("tick")
        return 0.0

    ring = LoopRing(np.zeros(8), np.zeros(8), np.zeros(8), np.zeros(1, dtype=np.int64))
    run_on_arrivals(
        wait,
        lambda: current[0],
        tick,
        ring,
        stop,
        step=STEP,
        idle=lambda: calls.append("idle"),
        between=lambda: None,
        went_back=lambda: calls.append("went back"),
        poll=0.0,
    )
    return ticks, calls


def test_one_tick_per_new_stamp_and_idle_in_silence() -> None:
    ticks, calls = run([0.001, 0.002, 0.002, None, 0.004])
    assert [now for now, _ in ticks] == [0.001, 0.002, 0.004]
    assert [round(dt, 9) for _, dt in ticks] == [STEP, 0.001, 0.002]
    assert calls.count("idle") == 2  # the silent wait, and the end of the stamps
    assert "went back" not in calls


def test_a_stamp_going_back_is_reported_before_its_tick_and_restarts_the_step() -> None:
    ticks, calls = run([5.000, 5.001, 0.001, 0.002])
    assert [now for now, _ in ticks] == [5.000, 5.001, 0.001, 0.002]
    assert [round(dt, 9) for _, dt in ticks] == [STEP, 0.001, STEP, 0.001]
    assert calls[:5] == ["tick", "tick", "went back", "tick", "tick"]
    assert calls.count("went back") == 1


def test_pinning_to_a_cpu_reports_what_it_got() -> None:
    import os

    from tmkit_control.realtime import pin_to_cpu

    assert pin_to_cpu(-1) == "any CPU"
    before = os.sched_getaffinity(0)
    try:
        cpu = min(before)
        assert pin_to_cpu(cpu) == f"CPU {cpu}" and os.sched_getaffinity(0) == {cpu}
        assert pin_to_cpu(10_000).startswith("any CPU (CPU 10000 refused")
    finally:
        os.sched_setaffinity(0, before)


def test_the_cpu_latency_is_held_while_the_descriptor_is_open() -> None:
    import os
    import struct

    from tmkit_control.realtime import hold_cpu_latency

    assert hold_cpu_latency(-1) == (None, "CPU wake-up latency not requested")
    fd, what = hold_cpu_latency(0)
    if fd is None:  # not permitted here (not root, or no such device): said so
        assert what.startswith("CPU wake-up latency not held (")
        return
    try:
        assert what == "CPU wake-up latency ≤ 0 µs"
        with open("/dev/cpu_dma_latency", "rb") as current:
            assert struct.unpack("i", current.read(4))[0] == 0
    finally:
        os.close(fd)
