"""The publisher thread of the loop's commands: every published command is one that
was written, whole (never half of one and half of another, though the writer writes
on through the reads), in order, the newest one last."""

from __future__ import annotations

import threading
import time

import numpy as np
from tmkit_control.command_output import CommandPublisher
from tmkit_control.shared import Seqlock


def test_published_commands_are_whole_and_in_order() -> None:
    n = 64
    sequence = np.zeros(1, dtype=np.int64)
    positions, velocities = np.zeros(n), np.zeros(n)
    lock = Seqlock(sequence, [positions, velocities])
    ready = threading.Semaphore(0)
    published: list[tuple[int, np.ndarray, np.ndarray]] = []

    def publish(p: np.ndarray, v: np.ndarray, seq: int) -> None:
        time.sleep(0.0002)  # a slow publisher: it must skip, never tear
        published.append((seq, p.copy(), v.copy()))

    publisher = CommandPublisher(
        n, lambda t: ready.acquire(timeout=t), lambda p, v: lock.read([p, v]), publish
    )
    for i in range(1, 3001):
        lock.begin()
        positions[:] = i
        velocities[:] = -i
        lock.end()
        ready.release()
        if i % 3 == 0:
            time.sleep(0.0001)
    time.sleep(0.2)
    publisher.close()
    sequences = [s for s, _, _ in published]
    assert sequences == sorted(set(sequences)) and sequences[-1] == 6000
    for seq, p, v in published:
        assert np.all(p == seq // 2) and np.all(v == -(seq // 2))  # one command, whole
    assert publisher.published == len(published)
    assert publisher.skipped == 3000 - len(published)


def test_a_failing_publish_is_counted_not_fatal() -> None:
    sequence = np.zeros(1, dtype=np.int64)
    values = np.zeros(3)
    lock = Seqlock(sequence, [values, values.copy()])
    ready = threading.Semaphore(0)
    calls = []

    def publish(p: np.ndarray, v: np.ndarray, seq: int) -> None:
        calls.append(seq)
        raise RuntimeError("publisher gone")

    publisher = CommandPublisher(
        3, lambda t: ready.acquire(timeout=t), lambda p, v: lock.read([p, v]), publish
    )
    for _ in range(2):
        lock.begin()
        lock.end()
        ready.release()
        time.sleep(0.05)
    publisher.close()
    assert calls == [2, 4] and publisher.errors == 2 and "publisher gone" in publisher.last_error
