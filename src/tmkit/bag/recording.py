"""What a recording holds, as values: its channels, chunks, counts and time range, its
messages, and for a damaged file where the readable part ends (see
:mod:`tmkit.bag.reader`, which produces them)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from tmkit.bag.qos import QosProfile, decode_offered_qos


@dataclass(frozen=True)
class ChannelInfo:
    """A recorded topic: channel id, topic, type (the schema name), encodings, schema
    text and the channel metadata."""

    id: int
    topic: str
    type_name: str
    message_encoding: str
    schema_encoding: str
    schema_text: str
    metadata: Mapping[str, str] = field(default_factory=dict)

    def offered_qos(self, file: str | Path) -> tuple[QosProfile, ...]:
        """The recorded publishers' QoS (``offered_qos_profiles``); raises
        :class:`BagError` naming ``file`` and the topic when it is malformed."""
        text = self.metadata.get("offered_qos_profiles", "")
        return decode_offered_qos(text, f"{file}: channel {self.topic}")


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: its channel, times (ns), sequence and serialized bytes."""

    channel: ChannelInfo
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes


@dataclass(frozen=True)
class Truncation:
    """Where the readable part of a damaged file ends (byte offset), and why."""

    valid_bytes: int
    file_bytes: int
    reason: str

    def describe(self) -> str:
        lost = self.file_bytes - self.valid_bytes
        return f"{self.reason} at byte {self.valid_bytes} of {self.file_bytes} ({lost} bytes lost)"


@dataclass(frozen=True)
class ChunkInfo:
    """A chunk: where it is, its compression, sizes (B) and log-time range (ns)."""

    offset: int
    compression: str
    compressed_bytes: int
    uncompressed_bytes: int
    start_ns: int
    end_ns: int


@dataclass(frozen=True)
class Recording:
    """What a recording holds: header, channels, chunks, message counts per channel id,
    the log-time range (ns; 0, 0 when empty), :class:`Truncation` for a damaged file,
    and the byte range ``data_start``..``data_end`` that messages are read from."""

    path: Path
    file_bytes: int
    profile: str
    library: str
    channels: Mapping[int, ChannelInfo]
    chunks: tuple[ChunkInfo, ...]
    message_counts: Mapping[int, int]
    start_ns: int
    end_ns: int
    truncation: Truncation | None
    data_start: int
    data_end: int

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())

    @property
    def complete(self) -> bool:
        return self.truncation is None
