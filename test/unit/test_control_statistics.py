"""Loop statistics: a window's percentiles, rate and overruns equal numpy's over the
recorded cycles, totals run on across windows, and recording allocates nothing."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from tmkit.control.statistics import LoopStatistics


def test_window_figures() -> None:
    rng = np.random.default_rng(2)
    stats = LoopStatistics(0.001, capacity=5000)
    periods = 0.001 + rng.normal(0.0, 0.00005, 3000)
    periods[::100] = 0.0015  # 30 overruns (> 1.1 ms)
    executions = rng.uniform(1e-4, 3e-4, 3000)
    qp = rng.uniform(3e-5, 6e-5, 3000)
    for p, e, q in zip(periods, executions, qp, strict=True):
        stats.record(p, e, q)
    summary = stats.summary()
    assert summary.cycles == 3000
    assert summary.overruns == int(np.sum(periods > 0.0011))
    assert summary.rate == pytest.approx(3000 / periods.sum(), rel=1e-12)
    assert summary.period_p99 == np.percentile(periods, 99)
    assert summary.period_max == periods.max()
    assert summary.qp_p50 == np.percentile(qp, 50)
    assert summary.exec_p99 == np.percentile(executions, 99)
    stats.record(0.002, 1e-4, 1e-5)
    second = stats.summary()
    assert second.cycles == 1 and second.overruns == 1
    assert second.total_cycles == 3001 and second.total_overruns == summary.overruns + 1
    empty = stats.summary()
    assert empty.cycles == 0 and empty.rate == 0.0 and empty.period_p99 == 0.0


def test_a_full_window_counts_what_it_cannot_keep() -> None:
    stats = LoopStatistics(0.001, capacity=10)
    for _ in range(25):
        stats.record(0.001, 1e-4, 1e-5)
    summary = stats.summary()
    assert summary.cycles == 25 and summary.dropped == 15


def test_record_allocates_nothing() -> None:
    stats = LoopStatistics(0.001, capacity=20000)
    stats.record(0.001, 1e-4, 1e-5)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for i in range(10000):
        stats.record(0.001 + (i % 7) * 1e-5, 1e-4, 1e-5)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert current - before < 512 and peak - before < 2048


def test_ring_reader_sees_what_the_writer_wrote() -> None:
    from tmkit.control.statistics import LoopRing, LoopRingReader

    capacity = 1000
    ring = LoopRing(
        np.zeros(capacity), np.zeros(capacity), np.zeros(capacity), np.zeros(1, np.int64)
    )
    reader = LoopRingReader(ring, 0.001)
    periods = np.r_[np.full(700, 0.001), np.full(5, 0.002)]
    for p in periods:
        ring.record(float(p), 1e-4, 2e-5)
    first = reader.summary()
    assert first.cycles == 705 and first.overruns == 5 and first.dropped == 0
    assert first.period_max == 0.002 and first.window == pytest.approx(periods.sum())
    # More than the ring holds between two summaries: the oldest are dropped, counted.
    for _ in range(2500):
        ring.record(0.001, 1e-4, 2e-5)
    second = reader.summary()
    assert second.cycles == 2500 and second.dropped == 1500 and second.overruns == 0
    assert second.total_cycles == 3205 and second.total_overruns == 5
    assert reader.summary().cycles == 0


def test_ring_record_allocates_nothing() -> None:
    from tmkit.control.statistics import LoopRing

    ring = LoopRing(np.zeros(100), np.zeros(100), np.zeros(100), np.zeros(1, np.int64))
    ring.record(0.001, 1e-4, 1e-5)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(5000):
        ring.record(0.001, 1e-4, 1e-5)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak - before < 1024
