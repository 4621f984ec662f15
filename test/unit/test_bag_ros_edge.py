"""QoS profiles cross the rclpy edge unchanged; message classes are found for every
kind of type name a topic can have; type hashes print as RIHS01_<hex>; a
subscription's lost messages are polled without an executor. (That DDS's lost count
is exact is shown across processes, in test/integration/test_recorder.py.)"""

from __future__ import annotations

import signal
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st
from rclpy.type_hash import TypeHash
from tmkit_bag.ros_edge import (
    LostMessages,
    from_rclpy_qos,
    message_class,
    one_line,
    take_serialized,
    to_rclpy_qos,
    type_hash_text,
)
from tmkit_bag.stop import StopRequest

from tmkit.bag import INFINITE, BagError, Durability, Liveliness, QosProfile, Reliability

durations = st.one_of(st.just(0), st.just(INFINITE), st.integers(1, 10**12))
profiles = st.builds(
    QosProfile,
    depth=st.integers(1, 10_000),
    reliability=st.sampled_from([Reliability.RELIABLE, Reliability.BEST_EFFORT]),
    durability=st.sampled_from([Durability.VOLATILE, Durability.TRANSIENT_LOCAL]),
    deadline_ns=durations,
    lifespan_ns=durations,
    liveliness=st.sampled_from([Liveliness.AUTOMATIC, Liveliness.MANUAL_BY_TOPIC]),
    liveliness_lease_duration_ns=durations,
    avoid_ros_namespace_conventions=st.booleans(),
)


@given(profiles)
def test_qos_round_trips_through_rclpy(profile: QosProfile) -> None:
    assert from_rclpy_qos(to_rclpy_qos(profile)) == profile


@pytest.mark.parametrize(
    ("type_name", "class_name"),
    [
        ("sensor_msgs/msg/JointState", "JointState"),
        ("action_msgs/msg/GoalStatusArray", "GoalStatusArray"),
        ("tmkit_interfaces/action/Plan_FeedbackMessage", "Plan_FeedbackMessage"),
        ("tmkit_interfaces/action/Plan_SendGoal_Event", "Plan_SendGoal_Event"),
        ("std_srvs/srv/Trigger_Event", "Trigger_Event"),
        ("std_srvs/srv/Trigger_Request", "Trigger_Request"),
    ],
)
def test_message_classes_by_type_name(type_name: str, class_name: str) -> None:
    assert message_class(type_name).__name__ == class_name


def test_missing_types_are_lookup_errors() -> None:
    with pytest.raises(LookupError, match="nowhere_msgs/msg/X is not installed"):
        message_class("nowhere_msgs/msg/X")
    with pytest.raises(LookupError):
        message_class("std_msgs/msg/NoSuchThing")


def test_type_hash_text() -> None:
    assert (
        type_hash_text(TypeHash(version=1, value=bytes(range(32))))
        == "RIHS01_" + bytes(range(32)).hex()
    )
    assert type_hash_text(TypeHash()) == ""


def test_errors_become_one_log_line() -> None:
    assert (
        one_line(BagError("bad thing", expected="a good thing"))
        == "bad thing (expected a good thing)"
    )
    assert one_line(ValueError("a\n  b")) == "a b"


def test_a_signal_ends_a_sleep_early() -> None:
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        stop = StopRequest().install()
        start = time.monotonic()
        signal.setitimer(signal.ITIMER_REAL, 0.1)
        signal.signal(signal.SIGALRM, lambda *_: signal.raise_signal(signal.SIGTERM))
        assert stop.sleep(10.0)
        assert time.monotonic() - start < 1.0
        assert stop.is_set() and stop.signal_name == "SIGTERM"
        assert StopRequest().sleep(0.01) is False
    finally:
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def test_lost_messages_are_polled_and_none_are_lost_in_order(ros_domain: int) -> None:
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        node = rclpy.create_node("lost_probe", context=context, enable_rosout=False)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        subscription = node.create_subscription(String, "/probe", lambda _m: None, qos, raw=True)
        lost = LostMessages(subscription)
        publisher = node.create_publisher(String, "/probe", qos)
        deadline = time.monotonic() + 10.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        for i in range(50):
            publisher.publish(String(data=str(i)))
        received: list[bytes] = []
        while len(received) < 50 and time.monotonic() < deadline:
            received += [data for data, _ in take_serialized(subscription)]
            time.sleep(0.01)
        assert len(received) == 50
        assert lost.take() == 0 and lost.take() == 0
        lost.destroy()
        node.destroy_node()  # the subscription goes after its event handle
    finally:
        rclpy.try_shutdown(context=context)
