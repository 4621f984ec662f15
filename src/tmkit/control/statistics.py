"""Timing statistics of the control loop, like ros2_control's: the loop records each
cycle's period, execution time and QP time into preallocated arrays (nothing is
allocated per cycle); a reporter thread takes a :class:`LoopSummary` of the window
since its last one at a low rate (percentiles are computed there, off the loop).

A cycle overruns when its period exceeds the target period by more than
``overrun_margin`` (10 %, as LoopStatistics.msg says). Times in s.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from tmkit.control.errors import ControlError


@dataclass(frozen=True)
class LoopSummary:
    """One window: its length (s), the achieved rate (Hz), period mean/p50/p99/max,
    execution p50/p99/max, QP p50/p99/max (s), cycles and overruns in the window and
    since the start. Percentiles of an empty window are 0."""

    window: float
    target_period: float
    rate: float
    period_mean: float
    period_p50: float
    period_p99: float
    period_max: float
    exec_p50: float
    exec_p99: float
    exec_max: float
    qp_p50: float
    qp_p99: float
    qp_max: float
    cycles: int
    overruns: int
    total_cycles: int
    total_overruns: int
    dropped: int  # cycles of the window beyond the capacity (not in the percentiles)


class LoopStatistics:
    """Per-cycle records over windows of up to ``capacity`` cycles."""

    def __init__(
        self, target_period: float, capacity: int = 8192, overrun_margin: float = 0.1
    ) -> None:
        if not (target_period > 0.0 and capacity > 0 and overrun_margin >= 0.0):
            raise ControlError("loop statistics need a positive period and capacity")
        self.target_period = target_period
        self._limit = target_period * (1.0 + overrun_margin)
        self._period = np.zeros(capacity)
        self._exec = np.zeros(capacity)
        self._qp = np.zeros(capacity)
        self._capacity = capacity
        self._count = 0  # cycles in the window (may exceed the capacity)
        self._overruns = 0
        self._elapsed = 0.0  # sum of periods in the window
        self._total_cycles = 0
        self._total_overruns = 0
        self._lock = threading.Lock()

    def record(self, period: float, execution: float, qp: float) -> None:
        """One cycle (the loop calls this; it allocates nothing)."""
        with self._lock:
            i = self._count
            if i < self._capacity:
                self._period[i] = period
                self._exec[i] = execution
                self._qp[i] = qp
            self._count = i + 1
            self._elapsed += period
            if period > self._limit:
                self._overruns += 1
                self._total_overruns += 1
            self._total_cycles += 1

    def summary(self) -> LoopSummary:
        """The window since the last summary (and start a new one)."""
        with self._lock:
            n = min(self._count, self._capacity)
            period = self._period[:n].copy()
            execution = self._exec[:n].copy()
            qp = self._qp[:n].copy()
            count, overruns, elapsed = self._count, self._overruns, self._elapsed
            totals = (self._total_cycles, self._total_overruns)
            self._count, self._overruns, self._elapsed = 0, 0, 0.0

        def percentiles(values: np.ndarray) -> tuple[float, float, float]:
            if len(values) == 0:
                return 0.0, 0.0, 0.0
            p50, p99 = np.percentile(values, [50.0, 99.0])
            return float(p50), float(p99), float(np.max(values))

        p50, p99, p_max = percentiles(period)
        e50, e99, e_max = percentiles(execution)
        q50, q99, q_max = percentiles(qp)
        return LoopSummary(
            window=elapsed,
            target_period=self.target_period,
            rate=count / elapsed if elapsed > 0.0 else 0.0,
            period_mean=float(np.mean(period)) if n else 0.0,
            period_p50=p50,
            period_p99=p99,
            period_max=p_max,
            exec_p50=e50,
            exec_p99=e99,
            exec_max=e_max,
            qp_p50=q50,
            qp_p99=q99,
            qp_max=q_max,
            cycles=count,
            overruns=overruns,
            total_cycles=totals[0],
            total_overruns=totals[1],
            dropped=max(0, count - self._capacity),
        )
