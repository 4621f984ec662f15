"""Reading recordings: the channels and counts of an MCAP file, its messages in log-time
order, and what can be recovered from a file whose writer was killed.

:func:`open_recording` reads a complete file's summary section (no message data is
touched). A file without a valid footer and summary (its writer was killed, or the
disk filled) is scanned from the start instead: every record up to the first one that
is cut short or damaged is kept, a chunk only when it decompresses to its recorded
size and CRC. The result then carries a :class:`Truncation` saying where the readable
part ends.

:func:`iter_messages` yields the messages of the readable part ordered by log time
(chunks are merged by their time ranges, so this holds for any writer's files).
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, ChunkIndex, Message, Schema, Statistics

from tmkit.bag.errors import BagError, NotMcapError
from tmkit.bag.output import describe_os_error
from tmkit.bag.recording import BagMessage, ChannelInfo, ChunkInfo, Recording, Truncation
from tmkit.bag.records import (
    MAGIC,
    ChunkRecord,
    DamagedRecord,
    chunk_start_time,
    has_magic,
    parse_chunk,
    parse_header,
    parse_record,
    parse_summary_record,
    read_footer,
    read_frames,
)


@dataclass
class _Collector:
    """Schemas, channels, chunks and message counts gathered while reading records."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunks: list[ChunkInfo] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0
    statistics: Statistics | None = None

    def add(self, record: ChunkRecord | Statistics | ChunkIndex | None) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Message):
            self.counts[record.channel_id] = self.counts.get(record.channel_id, 0) + 1
            t = record.log_time
            self.start_ns = t if self.start_ns is None else min(self.start_ns, t)
            self.end_ns = max(self.end_ns, t)
        elif isinstance(record, Statistics):
            self.statistics = record
        elif isinstance(record, ChunkIndex):
            self.chunks.append(
                ChunkInfo(
                    offset=record.chunk_start_offset,
                    compression=record.compression or "none",
                    compressed_bytes=record.compressed_size,
                    uncompressed_bytes=record.uncompressed_size,
                    start_ns=record.message_start_time,
                    end_ns=record.message_end_time,
                )
            )

    def add_chunk(self, offset: int, chunk: Chunk, records: list[ChunkRecord]) -> None:
        for record in records:
            self.add(record)
        self.chunks.append(
            ChunkInfo(
                offset=offset,
                compression=chunk.compression or "none",
                compressed_bytes=len(chunk.data),
                uncompressed_bytes=chunk.uncompressed_size,
                start_ns=chunk.message_start_time,
                end_ns=chunk.message_end_time,
            )
        )

    def channel_infos(self) -> dict[int, ChannelInfo]:
        infos = {}
        for channel_id, channel in sorted(self.channels.items()):
            schema = self.schemas.get(channel.schema_id)
            infos[channel_id] = ChannelInfo(
                id=channel.id,
                topic=channel.topic,
                type_name=schema.name if schema else "",
                message_encoding=channel.message_encoding,
                schema_encoding=schema.encoding if schema else "",
                schema_text=schema.data.decode("utf-8", errors="replace") if schema else "",
                metadata=dict(channel.metadata),
            )
        return infos


def _open(path: Path) -> BinaryIO:
    if not path.exists():
        raise BagError(f"{path}: no such file")
    if path.is_dir():
        raise BagError(f"{path}: is a directory", expected="an MCAP file")
    try:
        return path.open("rb")
    except OSError as error:
        raise BagError(f"{path}: cannot read: {describe_os_error(error)}") from error


def _scan_data(stream: BinaryIO, start: int, end: int, found: _Collector) -> int | Truncation:
    """Collect every record of the data section: the offset after its DataEnd record,
    or the truncation where the data is cut or damaged."""
    offset = start
    try:
        for frame in read_frames(stream, start, end):
            offset = frame.offset
            if frame.opcode == Opcode.DATA_END:
                return frame.end
            if frame.opcode == Opcode.CHUNK:
                chunk, records = parse_chunk(stream, frame)
                found.add_chunk(frame.offset, chunk, records)
            else:
                found.add(parse_record(stream, frame))
            offset = frame.end
    except DamagedRecord as damage:
        return Truncation(damage.offset, end, damage.reason)
    return Truncation(offset, end, "the file ends before its data-end record")


def _read_summary(stream: BinaryIO, start: int, end: int) -> _Collector | None:
    """The summary section's schemas, channels, statistics and chunk indexes; ``None``
    when it lacks the statistics or the channels (then the data must be scanned)."""
    found = _Collector()
    try:
        for frame in read_frames(stream, start, end):
            found.add(parse_summary_record(stream, frame))
    except DamagedRecord:
        return None
    stats = found.statistics
    if stats is None or len(found.channels) < stats.channel_count:
        return None
    found.counts = {i: stats.channel_message_counts.get(i, 0) for i in found.channels}
    found.start_ns = stats.message_start_time
    found.end_ns = stats.message_end_time
    return found


def open_recording(path: str | Path) -> Recording:
    """The channels, chunks and counts of the MCAP file at ``path``.

    Raises :class:`NotMcapError` when it is not an MCAP file and :class:`BagError` when
    it cannot be read at all (missing, a directory, no permission, damaged header). A
    file cut short is not an error: the result's ``truncation`` says what was lost.
    """
    path = Path(path)
    with _open(path) as stream:
        stream.seek(0, 2)
        size = stream.tell()
        if not has_magic(stream):
            raise NotMcapError(
                f"{path}: not an MCAP file (it does not start with the MCAP magic)",
                expected="a file written by an MCAP writer (rosbag2, Foxglove, tmkit recorder)",
            )
        try:
            first = next(read_frames(stream, len(MAGIC), size))
            header = parse_header(stream, first)
        except (StopIteration, DamagedRecord) as error:
            raise BagError(f"{path}: the MCAP header record is missing or damaged") from error
        footer = read_footer(stream, size)
        summary_start = footer.summary_start if footer is not None else 0
        found = _read_summary(stream, summary_start, size) if summary_start else None
        truncation = None
        data_end = summary_start or size
        if found is None:
            found = _Collector()
            scanned = _scan_data(stream, first.end, data_end, found)
            if isinstance(scanned, Truncation):
                truncation = Truncation(scanned.valid_bytes, size, scanned.reason)
                data_end = scanned.valid_bytes
            elif footer is None:
                reason = "every message is intact, but the summary section is missing or cut"
                truncation = Truncation(scanned, size, reason)
                data_end = scanned
        for channel_id in found.channels:
            found.counts.setdefault(channel_id, 0)
        return Recording(
            path=path,
            file_bytes=size,
            profile=header.profile,
            library=header.library,
            channels=found.channel_infos(),
            chunks=tuple(sorted(found.chunks, key=lambda c: c.offset)),
            message_counts=dict(sorted(found.counts.items())),
            start_ns=found.start_ns or 0,
            end_ns=found.end_ns,
            truncation=truncation,
            data_start=first.end,
            data_end=data_end,
        )


def iter_messages(
    recording: Recording, accept: Callable[[ChannelInfo], bool] | None = None
) -> Iterator[BagMessage]:
    """The messages of the readable part of ``recording`` ordered by log time (ties in
    file order), only those of channels ``accept`` returns true for.

    Chunks are decompressed one at a time, in the order of their first log time; only
    chunks whose time ranges overlap are held in memory together. Raises
    :class:`BagError` when a chunk that :func:`open_recording` did not check (in a
    complete file) turns out to be damaged.
    """
    channels = recording.channels
    wanted = {i for i, c in channels.items() if accept is None or accept(c)}
    with _open(recording.path) as stream:
        units: list[tuple[int, int, BagMessage | None]] = []  # (start ns, offset, loose msg)
        try:
            for frame in read_frames(stream, recording.data_start, recording.data_end):
                if frame.opcode == Opcode.CHUNK:
                    units.append((chunk_start_time(stream, frame), frame.offset, None))
                elif frame.opcode == Opcode.MESSAGE:
                    record = parse_record(stream, frame)
                    if isinstance(record, Message) and record.channel_id in wanted:
                        message = _message(record, channels[record.channel_id])
                        units.append((record.log_time, frame.offset, message))
        except DamagedRecord as damage:
            raise BagError(f"{recording.path}: {damage}") from damage
        units.sort(key=lambda u: (u[0], u[1]))
        pending: list[tuple[int, int, int, BagMessage]] = []
        serial = 0
        for start_ns, offset, loose in units:
            while pending and pending[0][0] < start_ns:
                yield heapq.heappop(pending)[3]
            if loose is not None:
                batch = [loose]
            else:
                batch = _chunk_messages(stream, recording, offset, wanted)
            for message in batch:
                heapq.heappush(pending, (message.log_time_ns, offset, serial, message))
                serial += 1
        while pending:
            yield heapq.heappop(pending)[3]


def _message(record: Message, channel: ChannelInfo) -> BagMessage:
    return BagMessage(
        channel=channel,
        log_time_ns=record.log_time,
        publish_time_ns=record.publish_time,
        sequence=record.sequence,
        data=record.data,
    )


def _chunk_messages(
    stream: BinaryIO, recording: Recording, offset: int, wanted: set[int]
) -> list[BagMessage]:
    try:
        frame = next(read_frames(stream, offset, recording.data_end))
        _, records = parse_chunk(stream, frame)
    except DamagedRecord as damage:
        raise BagError(f"{recording.path}: {damage}") from damage
    return [
        _message(r, recording.channels[r.channel_id])
        for r in records
        if isinstance(r, Message) and r.channel_id in wanted
    ]
