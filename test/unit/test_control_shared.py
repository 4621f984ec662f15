"""Shared memory between processes: a seqlock over arrays written by another process
never yields a torn read, and writing allocates nothing."""

from __future__ import annotations

import multiprocessing
import tracemalloc

import numpy as np
from tmkit_control.shared import Seqlock, SharedArrays

LAYOUT = {"seq": ((1,), "int64"), "a": ((500,), "float64"), "b": ((500,), "float64"),
          "done": ((1,), "int64")}  # fmt: skip


def writer(name: str, count: int) -> None:
    shared = SharedArrays(LAYOUT, name=name)
    lock = Seqlock(shared["seq"], [shared["a"], shared["b"]])
    for i in range(1, count + 1):
        lock.begin()
        shared["a"][:] = i
        shared["b"][:] = -i
        lock.end()
    shared["done"][0] = 1
    shared.close()


def test_reads_across_processes_are_never_torn() -> None:
    shared = SharedArrays(LAYOUT, create=True)
    try:
        lock = Seqlock(shared["seq"], [shared["a"], shared["b"]])
        a, b = np.zeros(500), np.zeros(500)
        process = multiprocessing.get_context("spawn").Process(
            target=writer, args=(shared.name, 200_000)
        )
        process.start()
        reads, values = 0, set()
        while not shared["done"][0]:
            if lock.read([a, b]) >= 0:
                reads += 1
                assert a[0] == a[-1] == -b[0] == -b[-1]  # one write, whole
                values.add(a[0])
        process.join(30)
        assert process.exitcode == 0 and reads > 10 and len(values) > 2
        assert lock.read([a, b]) == 400_000 and a[0] == 200_000
    finally:
        shared.close()


def test_writing_allocates_nothing() -> None:
    shared = SharedArrays(LAYOUT, create=True)
    try:
        lock = Seqlock(shared["seq"], [shared["a"], shared["b"]])
        source = np.ones(500)
        lock.begin()
        lock.end()
        tracemalloc.start()
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for _ in range(1000):
            lock.begin()
            np.copyto(shared["a"], source)
            lock.end()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak - before < 1024
    finally:
        shared.close()
