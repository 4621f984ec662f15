"""The edge between rclpy and the ROS-free recording core: QoS profiles, message
classes by type name, type hashes, and taking serialized messages."""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from typing import Any

from rclpy.duration import Duration, Infinite
from rclpy.event_handler import QoSSubscriptionEventType
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.subscription import Subscription

from tmkit.bag import INFINITE, Durability, History, Liveliness, QosProfile, Reliability
from tmkit.bag.definitions import parse_type_name
from tmkit.errors import TmkitError


def one_line(error: Exception) -> str:
    """An error as one log line: its message, then what was expected."""
    if isinstance(error, TmkitError):
        text = f"{error.location}: {error.message}" if error.location else error.message
        return f"{text} (expected {error.expected})" if error.expected else text
    return " ".join(str(error).split())


def _duration(ns: int) -> Duration:
    return Infinite if ns >= INFINITE else Duration(nanoseconds=ns)


def to_rclpy_qos(profile: QosProfile) -> QoSProfile:
    """An rclpy QoS profile with the policies of ``profile``."""
    return QoSProfile(
        history=HistoryPolicy(int(profile.history)),
        depth=max(1, profile.depth),
        reliability=ReliabilityPolicy(int(profile.reliability)),
        durability=DurabilityPolicy(int(profile.durability)),
        deadline=_duration(profile.deadline_ns),
        lifespan=_duration(profile.lifespan_ns),
        liveliness=LivelinessPolicy(int(profile.liveliness)),
        liveliness_lease_duration=_duration(profile.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def from_rclpy_qos(qos: QoSProfile) -> QosProfile:
    """The core's view of an rclpy QoS profile (as a discovered endpoint reports it)."""
    return QosProfile(
        history=History(int(qos.history)),
        depth=int(qos.depth),
        reliability=Reliability(int(qos.reliability)),
        durability=Durability(int(qos.durability)),
        deadline_ns=min(INFINITE, int(qos.deadline.nanoseconds)),
        lifespan_ns=min(INFINITE, int(qos.lifespan.nanoseconds)),
        liveliness=Liveliness(int(qos.liveliness)),
        liveliness_lease_duration_ns=min(INFINITE, int(qos.liveliness_lease_duration.nanoseconds)),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),
    )


def message_class(type_name: str) -> Any:
    """The Python class of a message type: ``pkg/msg/Name``, and the types generated for
    services and actions (``pkg/srv/X_Request``, ``pkg/action/X_FeedbackMessage``...).

    Raises :class:`LookupError` naming the type when it is not installed.
    """
    itype = parse_type_name(type_name)
    try:
        module = importlib.import_module(f"{itype.package}.{itype.kind}")
        if itype.kind == "msg":
            return getattr(module, itype.name)
        base = itype.name.split("_", 1)[0]
        interface = getattr(module, base)
        generated = importlib.import_module(interface.__module__)
        return getattr(generated, itype.name)
    except (ImportError, AttributeError) as error:
        raise LookupError(f"message type {type_name} is not installed ({error})") from error


def type_hash_text(endpoint_hash: Any) -> str:
    """``RIHS01_<hex>`` for an endpoint's type hash; empty when unknown."""
    version = int(getattr(endpoint_hash, "version", -1))
    value = bytes(getattr(endpoint_hash, "value", b""))
    if version <= 0 or not any(value):
        return ""
    return f"RIHS{version:02d}_{value.hex()}"


def take_serialized(subscription: Subscription) -> Iterator[tuple[bytes, dict[str, Any]]]:
    """Every message waiting in a raw subscription's history, with its message info
    (``source_timestamp``, ``received_timestamp``, ``publication_sequence_number``).

    This is what rclpy's executors do for one ready subscription (take under the
    handle's lock), done until the history is empty: a recorder polling its
    subscriptions this way costs a fraction of an executor wake-up per message.
    """
    handle = subscription.handle
    msg_type = subscription.msg_type
    while True:
        with handle:
            taken = handle.take_message(msg_type, True)
        if taken is None:
            return
        yield taken[0], taken[1]


class LostMessages:
    """The messages DDS reports lost before they reached one subscription, polled.

    With rclpy's event callbacks, the recorder's executor woke at the message rate
    (92 % of a core against 18 % at 2 kHz of messages, on Fast DDS). This takes the
    message-lost status directly instead (what rclpy's event handler does once the
    wait set says it is ready), so it costs nothing between polls.

    Raises rclpy's ``UnsupportedEventTypeError`` when the RMW does not report lost
    messages.
    """

    def __init__(self, subscription: Subscription) -> None:
        handle = subscription.handle
        with handle:
            self._event = rclpy_implementation.EventHandle(
                handle, QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST
            )

    def take(self) -> int:
        """Messages lost since the last call."""
        with self._event:
            status = self._event.take_event()
        return int(status.total_count_change) if status is not None else 0

    def destroy(self) -> None:
        self._event.destroy_when_not_in_use()
