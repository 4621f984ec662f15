"""The simulation node's messages, built once and refilled in place.

:class:`RosOutputs` publishes what the simulation thread hands it: ``/joint_states``
(``sensor_msgs/JointState``: every joint by URDF name, positions rad or m, velocities,
efforts N·m or N), ``/clock`` (``rosgraph_msgs/Clock``) and ``/sim/object_poses``
(``tf2_msgs/TFMessage``: each movable object's true pose in the root frame). The
messages are made once; each publication writes numbers into them (the JointState's
arrays are ``array.array`` buffers viewed as numpy arrays), so a 1 kHz stream makes no
new messages.
"""

from __future__ import annotations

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
        self._joint_msg = JointState(name=list(joint_names))
        self._joint_msg.position = [0.0] * n
        self._joint_msg.velocity = [0.0] * n
        self._joint_msg.effort = [0.0] * n
        # numpy views of the message's own arrays: filled in place before each publish
        self._p = np.frombuffer(self._joint_msg.position, dtype=np.float64)
        self._v = np.frombuffer(self._joint_msg.velocity, dtype=np.float64)
        self._e = np.frombuffer(self._joint_msg.effort, dtype=np.float64)
        self._clock_msg = Clock()
        self._objects_msg = TFMessage(
            transforms=[
                TransformStamped(header=Header(frame_id=root_frame), child_frame_id=name)
                for name in object_names
            ]
        )

    def joint_buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The message's positions, velocities and efforts as numpy views to fill."""
        return self._p, self._v, self._e

    def joint_states(self, stamp_ns: int) -> None:
        set_time(self._joint_msg.header.stamp, stamp_ns)
        self._joint_pub.publish(self._joint_msg)

    def clock(self, stamp_ns: int) -> None:
        set_time(self._clock_msg.clock, stamp_ns)
        self._clock_pub.publish(self._clock_msg)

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
