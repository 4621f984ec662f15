"""sensor_msgs/JointState messages for /joint_commands, serialized by patching a
template: the names never change, so the bytes of one message are the template with
the stamp and the two arrays written in. Publishing those bytes (rclpy's
``publish(bytes)``) skips building a Python message and converting it each tick.

The template comes from rclpy's own serializer with sentinel values, whose byte
offsets locate the fields; a unit test checks the patched bytes deserialize to the
message they stand for.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

_SEC, _NANOSEC = 0x1A2B3C4D, 0x0E1F2A3B


class JointStateBytes:
    """Serialized JointState messages over ``names`` with positions and velocities."""

    def __init__(self, names: Sequence[str]) -> None:
        from rclpy.serialization import serialize_message
        from sensor_msgs.msg import JointState

        n = len(names)
        if n == 0:
            raise ValueError("a joint command needs at least one joint")
        message = JointState()
        message.name = list(names)
        message.header.stamp.sec, message.header.stamp.nanosec = _SEC, _NANOSEC
        positions = np.arange(n, dtype=np.float64) * 1e-300 + 1.2345678901e-290
        velocities = np.arange(n, dtype=np.float64) * 1e-300 + 9.8765432109e-280
        message.position = positions.tolist()
        message.velocity = velocities.tolist()
        template = bytes(serialize_message(message))
        stamp = template.find(struct.pack("<iI", _SEC, _NANOSEC))
        p = template.find(positions.tobytes())
        v = template.find(velocities.tobytes())
        if min(stamp, p, v) < 0 or template[:2] != b"\x00\x01":
            raise ValueError("unexpected serialization of sensor_msgs/JointState")
        self._buffer = bytearray(template)
        self._stamp = stamp
        self._positions = np.frombuffer(self._buffer, dtype=np.float64, count=n, offset=p)
        self._velocities = np.frombuffer(self._buffer, dtype=np.float64, count=n, offset=v)

    def message(
        self, sec: int, nanosec: int, positions: FloatArray, velocities: FloatArray
    ) -> bytes:
        """The serialized message with this stamp and these values."""
        struct.pack_into("<iI", self._buffer, self._stamp, sec, nanosec)
        np.copyto(self._positions, positions)
        np.copyto(self._velocities, velocities)
        return bytes(self._buffer)
