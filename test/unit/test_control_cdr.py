"""The /joint_commands bytes: a patched template deserializes to exactly the message it
stands for, whatever the stamp and values."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st


@settings(max_examples=50, deadline=None)
@given(
    n=st.integers(1, 20),
    sec=st.integers(0, 2**31 - 1),
    nanosec=st.integers(0, 999_999_999),
    seed=st.integers(0, 1000),
)
def test_template_bytes_are_the_message(n: int, sec: int, nanosec: int, seed: int) -> None:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from tmkit_control.cdr import JointStateBytes

    names = [f"joint_{i}" * (1 + i % 3) for i in range(n)]
    writer = JointStateBytes(names)
    rng = np.random.default_rng(seed)
    positions, velocities = rng.normal(size=n), rng.normal(size=n)
    message = deserialize_message(writer.message(sec, nanosec, positions, velocities), JointState)
    assert list(message.name) == names
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (sec, nanosec)
    np.testing.assert_array_equal(message.position, positions)
    np.testing.assert_array_equal(message.velocity, velocities)
    assert len(message.effort) == 0
