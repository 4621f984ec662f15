"""The simulation node's messages: the serialized joint state reads back as the numbers
written into it, object poses and images carry what they were given."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tmkit_sim.convert import NS, RosOutputs, SerializedJointState, image_msg

NAMES = ("head_pan", "right_s0", "r_gripper_r_finger_joint")


class Recorder:
    def __init__(self) -> None:
        self.sent: list[object] = []

    def publish(self, message: object) -> None:
        self.sent.append(message)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(allow_nan=False, width=64), min_size=9, max_size=9),
    st.integers(0, 2**62),
)
def test_serialized_joint_state_reads_back(values: list[float], stamp: int) -> None:
    state = SerializedJointState(NAMES)
    state.position[:] = values[0:3]
    state.velocity[:] = values[3:6]
    state.effort[:] = values[6:9]
    state.set_stamp(stamp % (2**31 * NS))
    message = state.message()
    assert list(message.name) == list(NAMES)
    assert list(message.position) == values[0:3]
    assert list(message.velocity) == values[3:6]
    assert list(message.effort) == values[6:9]
    sec, nanosec = divmod(stamp % (2**31 * NS), NS)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (sec, nanosec)


def test_outputs_publish_joint_states_clock_and_objects() -> None:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    joints, clock, objects = Recorder(), Recorder(), Recorder()
    outputs = RosOutputs(joints, clock, objects, NAMES, ("block_a",), "world")
    p, v, e = outputs.joint_buffers()
    p[:], v[:], e[:] = (1.0, 2.0, 3.0), (0.1, 0.2, 0.3), (-5.0, 0.0, 5.0)
    outputs.joint_states(1_500_000_000)
    state = deserialize_message(joints.sent[0], JointState)
    assert list(state.position) == [1.0, 2.0, 3.0] and state.header.stamp.sec == 1
    assert state.header.stamp.nanosec == 500_000_000
    outputs.clock(2_000_000_001)
    from rosgraph_msgs.msg import Clock

    tick = deserialize_message(clock.sent[0], Clock)
    assert (tick.clock.sec, tick.clock.nanosec) == (2, 1)
    outputs.objects(7, np.array([[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]]))
    transform = objects.sent[0].transforms[0]
    assert transform.header.frame_id == "world" and transform.child_frame_id == "block_a"
    assert transform.transform.translation.y == 2.0 and transform.transform.rotation.w == 1.0
    assert transform.header.stamp.nanosec == 7


def test_a_scene_without_joints_publishes_empty_states() -> None:
    joints = Recorder()
    outputs = RosOutputs(joints, Recorder(), Recorder(), (), (), "world")
    assert all(b.size == 0 for b in outputs.joint_buffers())
    outputs.joint_states(3)
    assert list(joints.sent[0].name) == [] and joints.sent[0].header.stamp.nanosec == 3
    with pytest.raises(ValueError):
        SerializedJointState(())


def test_image_message() -> None:
    pixels = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    image = image_msg(pixels, 1_000_000_005, "overview")
    assert (image.height, image.width, image.step, image.encoding) == (2, 3, 9, "rgb8")
    assert bytes(image.data) == pixels.tobytes() and image.header.frame_id == "overview"
