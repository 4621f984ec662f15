"""The summary of a recording that ``tmkit mcap info`` prints: topics, types, message
counts, duration, compression, chunks, and for a damaged file what was recovered."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from tmkit.bag.errors import BagError
from tmkit.bag.reader import open_recording
from tmkit.bag.recording import Recording, Truncation


@dataclass(frozen=True)
class TopicSummary:
    """One topic: name, type, message count, schema encoding, whether it was latched
    (every recorded publisher was transient local) and its publishers' QoS count."""

    topic: str
    type_name: str
    message_count: int
    schema_encoding: str
    latched: bool
    publishers: int


@dataclass(frozen=True)
class BagSummary:
    """A recording's summary. Times are ns since the epoch, duration in s."""

    path: Path
    file_bytes: int
    profile: str
    library: str
    topics: tuple[TopicSummary, ...]
    message_count: int
    start_ns: int
    end_ns: int
    compression: tuple[tuple[str, int], ...]  # (compression, chunks) pairs
    chunk_count: int
    truncation: Truncation | None

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) / 1e9


def summarize_recording(recording: Recording) -> BagSummary:
    """The summary of an opened recording (QoS metadata that cannot be read shows as
    no publishers; the player reports it as an error)."""
    topics = []
    for channel_id, channel in recording.channels.items():
        try:
            offers = channel.offered_qos(recording.path)
        except BagError:  # a summary does not fail on one channel's metadata
            offers = ()
        topics.append(
            TopicSummary(
                topic=channel.topic,
                type_name=channel.type_name,
                message_count=recording.message_counts.get(channel_id, 0),
                schema_encoding=channel.schema_encoding,
                latched=bool(offers) and all(p.latched for p in offers),
                publishers=len(offers),
            )
        )
    compressions = Counter(c.compression for c in recording.chunks)
    return BagSummary(
        path=recording.path,
        file_bytes=recording.file_bytes,
        profile=recording.profile,
        library=recording.library,
        topics=tuple(sorted(topics, key=lambda t: t.topic)),
        message_count=recording.message_count,
        start_ns=recording.start_ns,
        end_ns=recording.end_ns,
        compression=tuple(sorted(compressions.items())),
        chunk_count=len(recording.chunks),
        truncation=recording.truncation,
    )


def summarize(path: str | Path) -> BagSummary:
    """Open the recording at ``path`` and summarize it (see :func:`open_recording`)."""
    return summarize_recording(open_recording(path))


def _time(ns: int) -> str:
    when = datetime.fromtimestamp(ns / 1e9, tz=UTC)
    return f"{when:%Y-%m-%d %H:%M:%S}.{ns % 1_000_000_000 // 1000:06d} UTC ({ns / 1e9:.6f})"


def _size(n: int) -> str:
    if n < 1024:
        return f"{n} B"
    value = float(n)
    for unit in ("KiB", "MiB", "GiB"):
        value /= 1024
        if value < 1024 or unit == "GiB":
            break
    return f"{value:.1f} {unit} ({n} B)"


def format_summary(summary: BagSummary) -> str:
    """The summary as the text ``tmkit mcap info`` prints."""
    lines = [
        f"file:        {summary.path}",
        f"size:        {_size(summary.file_bytes)}",
        f"profile:     {summary.profile or '(none)'}",
        f"library:     {summary.library or '(none)'}",
        f"messages:    {summary.message_count}",
    ]
    if summary.message_count:
        lines += [
            f"duration:    {summary.duration_s:.3f} s",
            f"start:       {_time(summary.start_ns)}",
            f"end:         {_time(summary.end_ns)}",
        ]
    chunks = ", ".join(f"{name}: {n}" for name, n in summary.compression) or "no chunks"
    lines.append(f"chunks:      {summary.chunk_count} ({chunks})")
    if summary.truncation is not None:
        cut = summary.truncation
        lines.append(
            f"recovered:   {summary.message_count} messages in {summary.chunk_count} chunks"
        )
        lines.append(f"damaged:     {cut.describe()}")
    lines.append(f"topics:      {len(summary.topics)}")
    if summary.topics:
        width_topic = max(len(t.topic) for t in summary.topics)
        width_type = max(len(t.type_name) for t in summary.topics)
        width_count = max(len(str(t.message_count)) for t in summary.topics)
        for t in summary.topics:
            flags = []
            if t.latched:
                flags.append("latched")
            if t.schema_encoding not in ("ros2msg", "ros2idl"):
                flags.append(f"schema: {t.schema_encoding or 'none'}")
            extra = f"  ({', '.join(flags)})" if flags else ""
            lines.append(
                f"  {t.topic:<{width_topic}}  {t.type_name:<{width_type}}  "
                f"{t.message_count:>{width_count}} msgs{extra}"
            )
    return "\n".join(lines)
