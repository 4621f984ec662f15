"""The simulation node's messages, built once and refilled in place.

:class:`RosOutputs` publishes what the simulation thread hands it: ``/joint_states``
(``sensor_msgs/JointState``: every joint by URDF name, positions rad or m, velocities,
efforts N·m or N), ``/clock`` (``rosgraph_msgs/Clock``) and ``/sim/object_poses``
(``tf2_msgs/TFMessage``: each movable object's true pose in the root frame). The
messages are made once; each publication writes numbers into them (the JointState is
kept serialized and its numbers written into the bytes), so a 1 kHz stream builds no
messages.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

NS = 1_000_000_000


def set_time(stamp: Time, ns: int) -> None:
    stamp.sec, stamp.nanosec = divmod(ns, NS)


def time_msg(ns: int) -> Time:
    stamp = Time()
    set_time(stamp, ns)
    return stamp


class SerializedJointState:
    """A ``sensor_msgs/JointState`` over fixed ``names`` kept serialized (CDR): the stamp
    and the three arrays are written into the bytes in place, and the bytes published
    as they are, so no message is built or converted per publication.

    The byte offsets come from serializing a message with sentinel values (rclpy's own
    serializer) and finding them; :meth:`message` reads the bytes back for checks.
    """

    def __init__(self, names: tuple[str, ...]) -> None:
        from rclpy.serialization import serialize_message

        n = len(names)
        if n == 0:
            raise ValueError("a serialized joint state needs at least one joint")
        sentinels = [
            np.arange(n, dtype=np.float64) + base for base in (1e6 + 0.25, 2e6 + 0.5, 3e6 + 0.75)
        ]
        msg = JointState(name=list(names))
        msg.position, msg.velocity, msg.effort = (list(map(float, a)) for a in sentinels)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 0x5EC0_0D5, 0x0A0B_0C0D
        data = serialize_message(msg)
        if data[:2] != b"\x00\x01":  # CDR little-endian encapsulation
            raise ValueError("the serializer did not write little-endian CDR")
        self.buffer = bytearray(data)
        stamp = data.find(struct.pack("<iI", msg.header.stamp.sec, msg.header.stamp.nanosec))
        offsets = [data.find(a.astype("<f8").tobytes()) for a in sentinels]
        if stamp < 0 or min(offsets) < 0:
            raise ValueError("sentinel values not found in the serialized joint state")
        self._stamp = stamp
        self.position, self.velocity, self.effort = (
            np.frombuffer(self.buffer, dtype="<f8", count=n, offset=o) for o in offsets
        )

    def set_stamp(self, stamp_ns: int) -> None:
        sec, nanosec = divmod(stamp_ns, NS)
        struct.pack_into("<iI", self.buffer, self._stamp, sec, nanosec)

    def serialized(self) -> bytes:
        return bytes(self.buffer)

    def message(self) -> JointState:
        from rclpy.serialization import deserialize_message

        return deserialize_message(bytes(self.buffer), JointState)


class RosOutputs:
    """The publishers of the simulation thread's outputs (see the module docstring)."""

    def __init__(
        self,
        joint_pub: Any,
        clock_pub: Any,
        objects_pub: Any,
        joint_names: tuple[str, ...],
        object_names: tuple[str, ...],
        root_frame: str,
    ) -> None:
        self._joint_pub, self._clock_pub, self._objects_pub = joint_pub, clock_pub, objects_pub
        n = len(joint_names)
        self._joints = SerializedJointState(joint_names) if n else None
        self._empty = JointState()
        self._buffers = (
            (self._joints.position, self._joints.velocity, self._joints.effort)
            if self._joints is not None
            else (np.zeros(0), np.zeros(0), np.zeros(0))
        )
        from rclpy.serialization import serialize_message

        # rosgraph_msgs/Clock is its stamp: CDR header, int32 sec, uint32 nanosec
        self._clock_header = serialize_message(Clock())[:4]
        self._objects_msg = TFMessage(
            transforms=[
                TransformStamped(header=Header(frame_id=root_frame), child_frame_id=name)
                for name in object_names
            ]
        )

    def joint_buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The message's positions, velocities and efforts as numpy views to fill."""
        return self._buffers

    def joint_states(self, stamp_ns: int) -> None:
        if self._joints is None:  # a scene without joints: an empty joint state
            set_time(self._empty.header.stamp, stamp_ns)
            self._joint_pub.publish(self._empty)
            return
        self._joints.set_stamp(stamp_ns)
        self._joint_pub.publish(self._joints.serialized())

    def clock(self, stamp_ns: int) -> None:
        sec, nanosec = divmod(stamp_ns, NS)
        self._clock_pub.publish(self._clock_header + struct.pack("<iI", sec, nanosec))

    def objects(self, stamp_ns: int, poses: np.ndarray) -> None:
        for transform, pose in zip(self._objects_msg.transforms, poses, strict=True):
            set_time(transform.header.stamp, stamp_ns)
            t, r = transform.transform.translation, transform.transform.rotation
            t.x, t.y, t.z = float(pose[0]), float(pose[1]), float(pose[2])
            r.x, r.y, r.z, r.w = float(pose[3]), float(pose[4]), float(pose[5]), float(pose[6])
        self._objects_pub.publish(self._objects_msg)


def image_msg(pixels: np.ndarray, stamp_ns: int, frame_id: str) -> Image:
    """An ``rgb8`` image of ``pixels`` (height × width × 3, uint8)."""
    height, width, _ = pixels.shape
    image = Image(
        header=Header(stamp=time_msg(stamp_ns), frame_id=frame_id),
        height=height,
        width=width,
        encoding="rgb8",
        is_bigendian=0,
        step=3 * width,
    )
    image.data = pixels.tobytes()
    return image
