"""MCAP record framing (tmkit.bag.records) under damaged lengths: regressions found by
fuzzing (test/fuzz/test_fuzz_mcap.py)."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from tmkit.bag.definitions import MessageDefinition
from tmkit.bag.errors import BagError
from tmkit.bag.reader import iter_messages, open_recording
from tmkit.bag.records import (
    FRAME_HEADER,
    MAGIC,
    MAX_CHUNK_BYTES,
    DamagedRecord,
    Frame,
    parse_chunk,
    read_frames,
)
from tmkit.bag.writer import BagWriter, TopicSpec, WriterOptions

STRING = MessageDefinition("std_msgs/msg/String", "ros2msg", "string data\n")
CHUNK = 0x06


def _recording(path: Path) -> bytes:
    writer = BagWriter.create(path, WriterOptions(compression="zstd", chunk_bytes=1024))
    channel = writer.add_topic(TopicSpec("/chatter", STRING))
    for i in range(60):
        writer.write(channel, 1000 * i, 1000 * i, struct.pack("<I", 4) + b"abc\x00", i)
    writer.close()
    return path.read_bytes()


def _with_huge_chunk_length(data: bytes) -> tuple[bytes, int]:
    """``data`` with its first chunk's records length set to 2^64 - 1, and that chunk's
    offset."""
    import io

    stream = io.BytesIO(data)
    frame = next(f for f in read_frames(stream, len(MAGIC), len(data)) if f.opcode == CHUNK)
    body = frame.offset + FRAME_HEADER
    (name_length,) = struct.unpack_from("<I", data, body + 28)
    length_at = body + 32 + name_length  # after times, size, crc and the compression name
    damaged = bytearray(data)
    struct.pack_into("<Q", damaged, length_at, 2**64 - 1)
    return bytes(damaged), frame.offset


def test_a_chunk_length_too_large_to_read_ends_the_readable_part(tmp_path: Path) -> None:
    """It raised a raw OverflowError ("cannot fit 'int' into an index-sized integer")."""
    damaged, offset = _with_huge_chunk_length(_recording(tmp_path / "a.mcap"))
    cut = tmp_path / "cut.mcap"  # no summary: the reader scans the data section
    cut.write_bytes(damaged[: len(damaged) // 2])
    recording = open_recording(cut)
    assert recording.truncation is not None and recording.truncation.valid_bytes == offset
    assert list(iter_messages(recording)) == []


def test_a_complete_file_with_such_a_chunk_names_the_file(tmp_path: Path) -> None:
    damaged, _ = _with_huge_chunk_length(_recording(tmp_path / "a.mcap"))
    path = tmp_path / "damaged.mcap"
    path.write_bytes(damaged)
    recording = open_recording(path)  # the summary is intact: chunks are read on demand
    with pytest.raises(BagError, match=r"damaged\.mcap"):
        list(iter_messages(recording))


@pytest.mark.parametrize("size", [MAX_CHUNK_BYTES + 1, 2**62])
def test_a_chunk_claiming_a_huge_uncompressed_size_is_damage(size: int) -> None:
    """zstd sizes its output by the recorded size when the frame does not say: a damaged
    size raised a raw MemoryError before the CRC could tell (fuzzing, 9 in 10^5)."""
    import io

    import zstandard

    data = zstandard.ZstdCompressor(write_content_size=False).compress(b"x" * 64)
    name = b"zstd"
    body = struct.pack("<QQQI", 0, 0, size, 0) + struct.pack("<I", len(name)) + name
    body += struct.pack("<Q", len(data)) + data
    stream = io.BytesIO(struct.pack("<BQ", CHUNK, len(body)) + body)
    with pytest.raises(DamagedRecord, match="chunk"):
        parse_chunk(stream, Frame(0, CHUNK, len(body)))
