"""The double buffer from the loop to the publisher thread: every published command is
one that was written, whole (never half of one and half of another), in order, the
newest one last; writing allocates nothing."""

from __future__ import annotations

import threading
import time
import tracemalloc

import numpy as np
from tmkit_control.command_output import CommandOutput


def test_published_commands_are_whole_and_in_order() -> None:
    n = 64
    published: list[tuple[int, np.ndarray, np.ndarray]] = []
    lock = threading.Lock()

    def publish(p: np.ndarray, v: np.ndarray, sequence: int) -> None:
        time.sleep(0.0002)  # a slow publisher: it must skip, never tear
        with lock:
            published.append((sequence, p.copy(), v.copy()))

    output = CommandOutput(n, publish)
    for i in range(1, 3001):
        output.write(np.full(n, float(i)), np.full(n, -float(i)))
        if i % 3 == 0:
            time.sleep(0.0001)
    time.sleep(0.1)
    output.close()
    sequences = [s for s, _, _ in published]
    assert sequences == sorted(set(sequences)) and sequences[-1] == 3000
    for sequence, p, v in published:
        assert np.all(p == sequence) and np.all(v == -sequence)  # one command, whole
    assert output.skipped == 3000 - len(published)


def test_a_failing_publish_is_counted_not_fatal() -> None:
    calls = []

    def publish(p: np.ndarray, v: np.ndarray, sequence: int) -> None:
        calls.append(sequence)
        raise RuntimeError("publisher gone")

    output = CommandOutput(3, publish)
    output.write(np.zeros(3), np.zeros(3))
    time.sleep(0.05)
    output.write(np.ones(3), np.zeros(3))
    time.sleep(0.05)
    output.close()
    assert calls == [1, 2] and output.errors == 2 and "publisher gone" in output.last_error


def test_write_allocates_nothing() -> None:
    output = CommandOutput(2000, lambda p, v, s: None)
    p, v = np.zeros(2000), np.zeros(2000)
    output.write(p, v)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(500):
        output.write(p, v)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    output.close()
    # The publisher thread's own copies are preallocated too; what is left is small.
    assert peak - before < 4096 < p.nbytes
