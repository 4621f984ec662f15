"""The record framing of MCAP files: magic, ``opcode | length | body`` frames, chunks.

An MCAP file is the magic, a Header record, the data section (schemas, channels,
messages, chunks holding those, message indexes...), a DataEnd record, the summary
section, a Footer record and the magic again. These functions read frames without
trusting the file: a frame that runs past the end of the readable region, or a chunk
that does not decompress to its recorded size and CRC, stops the scan with
:class:`DamagedRecord` naming the byte offset where the damage starts.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, ChunkIndex, Footer, Header, Message, Schema, Statistics
from mcap.stream_reader import breakup_chunk
from zstandard import ZstdError

MAGIC = b"\x89MCAP0\r\n"
FRAME_HEADER = 9  # opcode (1) + length (8)
FOOTER_FRAME = FRAME_HEADER + 8 + 8 + 4
_FRAME = struct.Struct("<BQ")
#: Errors the mcap library and the decompressors raise for damaged bytes.
DECODE_ERRORS: tuple[type[BaseException], ...] = (
    McapError,
    ValueError,
    OverflowError,  # a length too large to read (2^63 and more)
    struct.error,
    EOFError,
    RuntimeError,
    UnicodeDecodeError,
    zlib.error,
    ZstdError,  # lz4 raises RuntimeError
)
#: Decompressing a chunk may also fail to allocate the size the chunk claims.
_CHUNK_ERRORS: tuple[type[BaseException], ...] = (*DECODE_ERRORS, MemoryError)
ChunkRecord = Schema | Channel | Message
#: The largest uncompressed chunk a reader accepts (B): writers close chunks at a few MB
#: (this project's at 4 MiB, rosbag2's and Foxglove's at about 1 MB by default).
MAX_CHUNK_BYTES = 1 << 31
_DATA_RECORDS = (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE)


class DamagedRecord(Exception):  # noqa: N818 - a condition found in a file, not a bug
    """The readable part of a file ends at ``offset`` for ``reason``."""

    def __init__(self, offset: int, reason: str) -> None:
        super().__init__(f"{reason} (at byte {offset})")
        self.offset = offset
        self.reason = reason


@dataclass(frozen=True)
class Frame:
    """One record in the file: where it starts, its opcode and body length."""

    offset: int
    opcode: int
    length: int

    @property
    def end(self) -> int:
        return self.offset + FRAME_HEADER + self.length


def has_magic(stream: BinaryIO) -> bool:
    stream.seek(0)
    return stream.read(len(MAGIC)) == MAGIC


def read_frames(stream: BinaryIO, start: int, end: int) -> Iterator[Frame]:
    """The frames from ``start`` up to ``end`` (exclusive); raises :class:`DamagedRecord`
    when one is cut short. Stops after a DataEnd or Footer record."""
    offset = start
    while offset < end:
        if end - offset < FRAME_HEADER:
            raise DamagedRecord(offset, "the file ends inside a record header")
        stream.seek(offset)
        opcode, length = _FRAME.unpack(stream.read(FRAME_HEADER))
        frame = Frame(offset, opcode, length)
        if frame.end > end:
            name = Opcode(opcode).name.lower() if opcode in Opcode._value2member_map_ else "record"
            raise DamagedRecord(offset, f"the file ends inside a {name} record")
        yield frame
        if opcode in (Opcode.DATA_END, Opcode.FOOTER):
            return
        offset = frame.end


def read_body(stream: BinaryIO, frame: Frame) -> bytes:
    stream.seek(frame.offset + FRAME_HEADER)
    return stream.read(frame.length)


def _data_stream(body: bytes) -> ReadDataStream:
    return ReadDataStream(io.BytesIO(body))


def parse_header(stream: BinaryIO, frame: Frame) -> Header:
    if frame.opcode != Opcode.HEADER:
        raise DamagedRecord(frame.offset, "the file does not start with a header record")
    try:
        header: Header = Header.read(_data_stream(read_body(stream, frame)))
    except DECODE_ERRORS as error:
        raise DamagedRecord(frame.offset, f"the header record is damaged ({error})") from error
    return header


def parse_record(stream: BinaryIO, frame: Frame) -> ChunkRecord | None:
    """A Schema, Channel or Message record outside chunks; ``None`` for other opcodes."""
    try:
        body = read_body(stream, frame) if frame.opcode in _DATA_RECORDS else b""
        if frame.opcode == Opcode.MESSAGE:
            message: Message = Message.read(_data_stream(body), frame.length)
            return message
        if frame.opcode == Opcode.SCHEMA:
            schema: Schema = Schema.read(_data_stream(body))
            return schema
        if frame.opcode == Opcode.CHANNEL:
            channel: Channel = Channel.read(_data_stream(body))
            return channel
    except DECODE_ERRORS as error:
        raise DamagedRecord(frame.offset, f"a record is damaged ({error})") from error
    return None


def parse_summary_record(
    stream: BinaryIO, frame: Frame
) -> ChunkRecord | Statistics | ChunkIndex | None:
    """A record of the summary section (Statistics, ChunkIndex, Schema, Channel)."""
    try:
        if frame.opcode == Opcode.STATISTICS:
            stats: Statistics = Statistics.read(_data_stream(read_body(stream, frame)))
            return stats
        if frame.opcode == Opcode.CHUNK_INDEX:
            index: ChunkIndex = ChunkIndex.read(_data_stream(read_body(stream, frame)))
            return index
    except DECODE_ERRORS as error:
        raise DamagedRecord(frame.offset, f"a summary record is damaged ({error})") from error
    return parse_record(stream, frame)


def chunk_start_time(stream: BinaryIO, frame: Frame) -> int:
    """The earliest log time in a chunk (the first field of its body), ns."""
    stream.seek(frame.offset + FRAME_HEADER)
    (start,) = struct.unpack("<Q", stream.read(8))
    return int(start)


def parse_chunk(stream: BinaryIO, frame: Frame) -> tuple[Chunk, list[ChunkRecord]]:
    """A chunk and the records inside it, decompressed and checked against its CRC.

    The decompressor sizes its output by the chunk's recorded uncompressed size, so a
    size past :data:`MAX_CHUNK_BYTES` is damage (it would be allocated before the CRC
    can tell), and so is a size this process cannot allocate."""
    try:
        chunk: Chunk = Chunk.read(_data_stream(read_body(stream, frame)))
        if chunk.uncompressed_size > MAX_CHUNK_BYTES:
            raise DamagedRecord(
                frame.offset,
                f"a chunk claims {chunk.uncompressed_size} bytes uncompressed "
                f"(more than {MAX_CHUNK_BYTES})",
            )
        records = breakup_chunk(chunk, validate_crc=True)
    except _CHUNK_ERRORS as error:
        raise DamagedRecord(
            frame.offset, f"a chunk is damaged ({str(error) or 'too large to decompress here'})"
        ) from error
    return chunk, [r for r in records if isinstance(r, Schema | Channel | Message)]


def read_footer(stream: BinaryIO, size: int) -> Footer | None:
    """The footer of a complete file (magic, footer record, magic at the end); ``None``
    when the file does not end that way."""
    if size < len(MAGIC) * 2 + FOOTER_FRAME:
        return None
    stream.seek(size - len(MAGIC))
    if stream.read(len(MAGIC)) != MAGIC:
        return None
    offset = size - len(MAGIC) - FOOTER_FRAME
    stream.seek(offset)
    opcode, length = _FRAME.unpack(stream.read(FRAME_HEADER))
    if opcode != Opcode.FOOTER or length != FOOTER_FRAME - FRAME_HEADER:
        return None
    footer: Footer = Footer.read(_data_stream(stream.read(length)))
    if footer.summary_start and not len(MAGIC) <= footer.summary_start <= offset:
        return None
    return footer
