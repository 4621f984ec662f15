"""offered_qos_profiles round-trips, reads what rosbag2 writes (Jazzy names and the
integers of older distributions), and the subscribe/publish QoS rules hold."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tmkit.bag.errors import BagError
from tmkit.bag.qos import (
    INFINITE,
    Durability,
    History,
    Liveliness,
    QosProfile,
    Reliability,
    decode_offered_qos,
    encode_offered_qos,
    playback_qos,
    subscription_qos,
)

durations = st.one_of(st.just(0), st.just(INFINITE), st.integers(0, 10**12))
profiles = st.builds(
    QosProfile,
    history=st.sampled_from(History),
    depth=st.integers(0, 10_000),
    reliability=st.sampled_from(Reliability),
    durability=st.sampled_from(Durability),
    deadline_ns=durations,
    lifespan_ns=durations,
    liveliness=st.sampled_from(Liveliness),
    liveliness_lease_duration_ns=durations,
    avoid_ros_namespace_conventions=st.booleans(),
)

# What rosbag2 (Jazzy) writes for a latched publisher as Fast DDS reports it.
JAZZY_TEXT = """- history: unknown
  depth: 0
  reliability: reliable
  durability: transient_local
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false"""

# The same as rosbag2 before Jazzy wrote it (policies as numbers, old infinity).
HUMBLE_TEXT = """- history: 3
  depth: 0
  reliability: 1
  durability: 1
  deadline:
    sec: 2147483647
    nsec: 4294967295
  lifespan:
    sec: 2147483647
    nsec: 4294967295
  liveliness: 1
  liveliness_lease_duration:
    sec: 2147483647
    nsec: 4294967295
  avoid_ros_namespace_conventions: false"""


@given(st.lists(profiles, max_size=4))
def test_encoding_round_trips(values: list[QosProfile]) -> None:
    assert decode_offered_qos(encode_offered_qos(values), "f") == tuple(values)


def test_jazzy_text_is_what_we_write() -> None:
    latched = QosProfile(
        history=History.UNKNOWN,
        depth=0,
        reliability=Reliability.RELIABLE,
        durability=Durability.TRANSIENT_LOCAL,
        deadline_ns=INFINITE,
        lifespan_ns=INFINITE,
        liveliness=Liveliness.AUTOMATIC,
        liveliness_lease_duration_ns=INFINITE,
    )
    assert encode_offered_qos([latched]) == JAZZY_TEXT
    assert decode_offered_qos(JAZZY_TEXT, "f") == (latched,)


def test_older_numeric_policies_are_read() -> None:
    (profile,) = decode_offered_qos(HUMBLE_TEXT, "f")
    assert profile.reliability == Reliability.RELIABLE
    assert profile.latched
    assert profile.liveliness == Liveliness.AUTOMATIC
    assert profile.deadline_ns == INFINITE  # the Fast DDS infinity of old recordings


def test_empty_metadata_means_no_profiles() -> None:
    assert decode_offered_qos("", "f") == ()
    assert decode_offered_qos("[]", "f") == ()


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("- history: sometimes", "history is 'sometimes'"),
        ("- depth: -1", "depth is -1"),
        ("- reliability: 9", "reliability is 9"),
        ("- colour: blue", "unknown QoS key 'colour'"),
        ("history: keep_last", "a YAML list"),
        ("- [unclosed", "not YAML"),
        ("- deadline: 5", "a mapping with sec, nsec"),
    ],
)
def test_malformed_metadata_names_where_and_what(text: str, fragment: str) -> None:
    with pytest.raises(BagError) as caught:
        decode_offered_qos(text, "run.mcap: channel /tf")
    assert str(caught.value).startswith("run.mcap: channel /tf: ")
    assert fragment in str(caught.value)


@given(st.lists(profiles, max_size=5), st.integers(1, 5000))
def test_subscription_matches_every_publisher(offers: list[QosProfile], depth: int) -> None:
    qos = subscription_qos(offers, depth)
    assert qos.depth == depth
    assert qos.history == History.KEEP_LAST
    all_reliable = bool(offers) and all(p.reliability == Reliability.RELIABLE for p in offers)
    all_latched = bool(offers) and all(p.durability == Durability.TRANSIENT_LOCAL for p in offers)
    assert (qos.reliability == Reliability.RELIABLE) == all_reliable
    assert qos.latched == all_latched
    # A reliable request never meets a best-effort offer; a latched one never a volatile.
    for p in offers:
        assert not (
            qos.reliability == Reliability.RELIABLE and p.reliability != Reliability.RELIABLE
        )
        assert not (qos.latched and not p.latched)


@given(st.lists(profiles, min_size=1, max_size=5), st.integers(1, 500))
def test_playback_reproduces_agreeing_offers(offers: list[QosProfile], min_depth: int) -> None:
    qos = playback_qos(offers, min_depth)
    assert qos.history == History.KEEP_LAST
    assert qos.reliability in (Reliability.RELIABLE, Reliability.BEST_EFFORT)
    assert qos.durability in (Durability.TRANSIENT_LOCAL, Durability.VOLATILE)
    first = offers[0]
    agree = all(
        (p.reliability, p.durability) == (first.reliability, first.durability) for p in offers
    )
    if not agree:
        assert (qos.reliability, qos.durability) == (Reliability.RELIABLE, Durability.VOLATILE)
    if qos.latched:
        assert qos.depth == sum(max(1, p.depth) for p in offers)
    else:
        assert qos.depth >= min_depth


def test_latched_topic_replays_latched_as_deep_as_its_publishers() -> None:
    latched = QosProfile(depth=1, durability=Durability.TRANSIENT_LOCAL)
    qos = playback_qos(
        [latched, latched, QosProfile(depth=0, durability=Durability.TRANSIENT_LOCAL)], 100
    )
    assert qos.latched and qos.depth == 3
    assert playback_qos([], 50) == QosProfile(depth=50)
