"""Joint states into the loop: mapped by name (any order, extra and missing joints),
complete once every joint was seen, velocities estimated when a message has none,
and read out without allocating."""

from __future__ import annotations

import tracemalloc

import numpy as np
from tmkit_control.state_input import JointStateInput


def test_mapping_by_name_and_completeness() -> None:
    state = JointStateInput(["a", "b", "c"])
    q = np.zeros(3)
    assert state.read(q) < 0.0 and not state.complete
    state.on_message(["c", "x", "a"], [3.0, 9.0, 1.0], [0.3, 0.0, 0.1], 1.0)
    assert not state.complete and state.missing() == ["b"]
    state.on_message(["b"], [2.0], [0.2], 1.001)
    assert state.complete and state.count == 2
    v = np.zeros(3)
    assert state.read(q, v) > 0.0
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(v, [0.1, 0.2, 0.3])


def test_velocity_estimated_without_velocities() -> None:
    state = JointStateInput(["a"])
    state.on_message(["a"], [1.0], [], 1.0)
    state.on_message(["a"], [1.01], [], 1.01)
    v = np.zeros(1)
    state.read(np.zeros(1), v)
    np.testing.assert_allclose(v, [1.0])
    state.on_message(["a", "b"], [1.0], [], 1.02)  # malformed: ignored
    q = np.zeros(1)
    state.read(q)
    assert q[0] == 1.01


def test_read_allocates_nothing() -> None:
    state = JointStateInput([f"j{i}" for i in range(2000)])
    state.on_message(state.names, list(range(2000)), [], 1.0)
    q, v = np.zeros(2000), np.zeros(2000)
    state.read(q, v)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(1000):
        state.read(q, v)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak - before < 1024
