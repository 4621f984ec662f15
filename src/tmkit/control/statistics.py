"""Timing statistics of the control loop, like ros2_control's: the loop records each
cycle's period, execution time and QP time into preallocated arrays (nothing is
allocated per cycle); a reporter takes a :class:`LoopSummary` of the window since its
last one at a low rate (percentiles are computed there, off the loop).

- :class:`LoopStatistics`: both sides in one process (a lock between threads);
- :class:`LoopRing` / :class:`LoopRingReader`: a ring of records in arrays the caller
  provides (shared memory between the loop's process and the reporter's): the writer
  fills an entry, then advances the counter; the reader takes the entries up to the
  counter it saw (entries overwritten before it came are counted as dropped).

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


def summarize(
    period: np.ndarray,
    execution: np.ndarray,
    qp: np.ndarray,
    target_period: float,
    *,
    cycles: int,
    overruns: int,
    elapsed: float,
    totals: tuple[int, int],
    dropped: int,
) -> LoopSummary:
    """The summary of one window's records (percentiles of what was kept)."""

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
        target_period=target_period,
        rate=cycles / elapsed if elapsed > 0.0 else 0.0,
        period_mean=float(np.mean(period)) if len(period) else 0.0,
        period_p50=p50,
        period_p99=p99,
        period_max=p_max,
        exec_p50=e50,
        exec_p99=e99,
        exec_max=e_max,
        qp_p50=q50,
        qp_p99=q99,
        qp_max=q_max,
        cycles=cycles,
        overruns=overruns,
        total_cycles=totals[0],
        total_overruns=totals[1],
        dropped=dropped,
    )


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

        return summarize(
            period,
            execution,
            qp,
            self.target_period,
            cycles=count,
            overruns=overruns,
            elapsed=elapsed,
            totals=totals,
            dropped=max(0, count - self._capacity),
        )


class LoopRing:
    """The writer's side of a ring of per-cycle records: ``period``, ``execution``,
    ``qp`` (equal-length float arrays) and ``counter`` (an int64 array of one: records
    written since the start). Allocates nothing per record."""

    def __init__(
        self, period: np.ndarray, execution: np.ndarray, qp: np.ndarray, counter: np.ndarray
    ) -> None:
        if not (len(period) == len(execution) == len(qp) > 0 and counter.shape == (1,)):
            raise ControlError("a loop ring needs three equal arrays and a counter of one")
        self.period, self.execution, self.qp, self.counter = period, execution, qp, counter
        self.capacity = len(period)
        self._written = int(counter[0])

    def record(self, period: float, execution: float, qp: float) -> None:
        i = self._written % self.capacity
        self.period[i] = period
        self.execution[i] = execution
        self.qp[i] = qp
        self._written += 1
        self.counter[0] = self._written  # after the entry: a reader never sees it half-made


class LoopRingReader:
    """The reporter's side: summaries of the records written since its last one."""

    def __init__(self, ring: LoopRing, target_period: float, overrun_margin: float = 0.1) -> None:
        self.ring = ring
        self.target_period = target_period
        self._limit = target_period * (1.0 + overrun_margin)
        self._read = int(ring.counter[0])
        self._total_cycles = 0
        self._total_overruns = 0

    def summary(self) -> LoopSummary:
        ring = self.ring
        written = int(ring.counter[0])
        count = written - self._read
        kept = min(count, ring.capacity)
        first = written - kept
        index = np.arange(first, written) % ring.capacity
        period, execution, qp = ring.period[index], ring.execution[index], ring.qp[index]
        # Entries the writer may have reused while they were copied are not trusted.
        if int(ring.counter[0]) - first > ring.capacity:
            overlap = int(ring.counter[0]) - first - ring.capacity
            period, execution, qp = period[overlap:], execution[overlap:], qp[overlap:]
        self._read = written
        overruns = int(np.sum(period > self._limit))
        self._total_cycles += count
        self._total_overruns += overruns
        return summarize(
            period,
            execution,
            qp,
            self.target_period,
            cycles=count,
            overruns=overruns,
            elapsed=float(np.sum(period)) * (count / len(period) if len(period) else 0.0),
            totals=(self._total_cycles, self._total_overruns),
            dropped=count - len(period),
        )
