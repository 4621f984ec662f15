"""QoS profiles of recorded topics, in the ``offered_qos_profiles`` channel metadata of
rosbag2, and the QoS a recorder subscribes with and a player publishes with.

``offered_qos_profiles`` is a YAML list with one entry per publisher the recorder saw::

    - history: keep_last
      depth: 10
      reliability: reliable
      durability: transient_local
      deadline:
        sec: 9223372036
        nsec: 854775807
      lifespan: ...
      liveliness: automatic
      liveliness_lease_duration: ...
      avoid_ros_namespace_conventions: false

Policies are written by name, as rosbag2 does since Jazzy (bag metadata version 9); the
integers of older recordings are read too. Durations are in nanoseconds here;
``INFINITE`` (2**63 - 1 ns) is rmw's infinite duration.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import yaml

from tmkit.bag.errors import BagError
from tmkit.errors import one_of

#: rmw's infinite duration, ns (``RMW_DURATION_INFINITE``: 9223372036 s 854775807 ns).
INFINITE = 2**63 - 1
NS_PER_S = 1_000_000_000
#: The infinities that Fast DDS and Connext reported before rmw had one (Foxy-era
#: recordings), as (sec, nsec); read as :data:`INFINITE`, as rosbag2 does.
LEGACY_INFINITIES = frozenset({(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)})


class History(enum.IntEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class Reliability(enum.IntEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class Durability(enum.IntEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class Liveliness(enum.IntEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


@dataclass(frozen=True)
class QosProfile:
    """One endpoint's QoS. The values of the enums are rmw's; durations are ns, with
    0 meaning "not specified" and :data:`INFINITE` infinite."""

    history: History = History.KEEP_LAST
    depth: int = 10
    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness: Liveliness = Liveliness.SYSTEM_DEFAULT
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False

    @property
    def latched(self) -> bool:
        return self.durability == Durability.TRANSIENT_LOCAL


_POLICIES: dict[str, type[enum.IntEnum]] = {
    "history": History,
    "reliability": Reliability,
    "durability": Durability,
    "liveliness": Liveliness,
}
_DURATIONS = {
    "deadline": "deadline_ns",
    "lifespan": "lifespan_ns",
    "liveliness_lease_duration": "liveliness_lease_duration_ns",
}


def _duration_yaml(ns: int, indent: str) -> str:
    sec, nsec = divmod(ns, NS_PER_S)
    return f"\n{indent}  sec: {sec}\n{indent}  nsec: {nsec}"


def encode_offered_qos(profiles: Sequence[QosProfile]) -> str:
    """The ``offered_qos_profiles`` YAML of ``profiles`` (as rosbag2 Jazzy writes it)."""
    if not profiles:
        return "[]"
    entries = []
    for p in profiles:
        lines = [
            f"- history: {p.history.name.lower()}",
            f"  depth: {p.depth}",
            f"  reliability: {p.reliability.name.lower()}",
            f"  durability: {p.durability.name.lower()}",
            "  deadline:" + _duration_yaml(p.deadline_ns, "  "),
            "  lifespan:" + _duration_yaml(p.lifespan_ns, "  "),
            f"  liveliness: {p.liveliness.name.lower()}",
            "  liveliness_lease_duration:" + _duration_yaml(p.liveliness_lease_duration_ns, "  "),
            f"  avoid_ros_namespace_conventions: {str(p.avoid_ros_namespace_conventions).lower()}",
        ]
        entries.append("\n".join(lines))
    return "\n".join(entries)


def _policy(value: Any, key: str, enum_type: type[enum.IntEnum], where: str) -> Any:
    names = {m.name.lower(): m for m in enum_type}
    if isinstance(value, bool):
        pass
    elif isinstance(value, int):
        try:
            return enum_type(value)
        except ValueError:
            pass
    elif isinstance(value, str) and value.strip().lower() in names:
        return names[value.strip().lower()]
    raise BagError(
        f"{where}: {key} is {value!r}",
        expected=one_of(names) + f" (or their numbers {sorted(int(m) for m in enum_type)})",
    )


def _nonnegative_int(value: Any, key: str, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise BagError(f"{where}: {key} is {value!r}", expected="a non-negative integer")
    return value


def _decode_profile(entry: Any, where: str) -> QosProfile:
    if not isinstance(entry, dict):
        raise BagError(f"{where}: an entry is {entry!r}", expected="a mapping of QoS policies")
    fields: dict[str, Any] = {}
    for key, value in entry.items():
        if key in _POLICIES:
            fields[key] = _policy(value, key, _POLICIES[key], where)
        elif key == "depth":
            fields["depth"] = _nonnegative_int(value, key, where)
        elif key in _DURATIONS:
            if not isinstance(value, dict):
                raise BagError(f"{where}: {key} is {value!r}", expected="a mapping with sec, nsec")
            sec = _nonnegative_int(value.get("sec", 0), f"{key}.sec", where)
            nsec = _nonnegative_int(value.get("nsec", 0), f"{key}.nsec", where)
            legacy = (sec, nsec) in LEGACY_INFINITIES
            fields[_DURATIONS[key]] = INFINITE if legacy else min(INFINITE, sec * NS_PER_S + nsec)
        elif key == "avoid_ros_namespace_conventions":
            fields[key] = bool(value)
        else:
            known = [*_POLICIES, "depth", *_DURATIONS, "avoid_ros_namespace_conventions"]
            raise BagError(f"{where}: unknown QoS key '{key}'", expected=one_of(known))
    return QosProfile(**fields)


def decode_offered_qos(text: str, where: str) -> tuple[QosProfile, ...]:
    """The profiles in an ``offered_qos_profiles`` YAML text; ``where`` names the file
    and channel in errors. An empty text means no profiles were recorded."""
    if not text.strip():
        return ()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise BagError(f"{where}: offered_qos_profiles is not YAML: {error}") from error
    if data is None:
        return ()
    if not isinstance(data, list):
        raise BagError(f"{where}: offered_qos_profiles is {data!r}", expected="a YAML list")
    return tuple(_decode_profile(entry, where) for entry in data)


def subscription_qos(offers: Sequence[QosProfile], depth: int) -> QosProfile:
    """The QoS that receives every message of the publishers ``offers`` describe.

    Reliable if every publisher is (a reliable subscription would not match a
    best-effort publisher), transient local if every publisher is (so their latched
    messages arrive), and a deep keep-last history of ``depth`` so that nothing is
    dropped while the recorder is busy.
    """
    everyone = bool(offers)
    reliable = everyone and all(p.reliability == Reliability.RELIABLE for p in offers)
    latched = everyone and all(p.durability == Durability.TRANSIENT_LOCAL for p in offers)
    return QosProfile(
        history=History.KEEP_LAST,
        depth=depth,
        reliability=Reliability.RELIABLE if reliable else Reliability.BEST_EFFORT,
        durability=Durability.TRANSIENT_LOCAL if latched else Durability.VOLATILE,
    )


def playback_qos(recorded: Sequence[QosProfile], min_depth: int) -> QosProfile:
    """The QoS a player publishes a recorded topic with.

    Reliability, durability, deadline and liveliness are the recorded publishers' when
    they all agree (otherwise reliable and volatile, which every subscription
    accepts). History is keep-last: for a latched topic as deep as all the recorded
    publishers together held (so late subscribers receive what they would have
    received from the original graph), otherwise at least ``min_depth``.
    """
    if not recorded:
        return QosProfile(depth=min_depth)
    first = recorded[0]
    same = all(
        (p.reliability, p.durability, p.deadline_ns, p.liveliness, p.liveliness_lease_duration_ns)
        == (
            first.reliability,
            first.durability,
            first.deadline_ns,
            first.liveliness,
            first.liveliness_lease_duration_ns,
        )
        for p in recorded
    )
    if not same:
        return QosProfile(depth=min_depth)
    base = replace(first, history=History.KEEP_LAST)
    if first.reliability not in (Reliability.RELIABLE, Reliability.BEST_EFFORT):
        base = replace(base, reliability=Reliability.RELIABLE)
    if first.durability not in (Durability.TRANSIENT_LOCAL, Durability.VOLATILE):
        base = replace(base, durability=Durability.VOLATILE)
    if first.liveliness not in (Liveliness.AUTOMATIC, Liveliness.MANUAL_BY_TOPIC):
        base = replace(base, liveliness=Liveliness.SYSTEM_DEFAULT)
    if base.latched:
        return replace(base, depth=sum(max(1, p.depth) for p in recorded))
    return replace(base, depth=max(min_depth, first.depth))
