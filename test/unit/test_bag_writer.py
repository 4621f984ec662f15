"""The writer's files read back exactly (with our reader and the mcap library's), chunks
close by size and by age, a file cut anywhere keeps every complete chunk, and write
errors stop the writer with a message naming the file."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from tmkit.bag.definitions import MessageDefinition
from tmkit.bag.errors import BagError, NotMcapError
from tmkit.bag.qos import Durability, QosProfile, decode_offered_qos
from tmkit.bag.reader import iter_messages, open_recording
from tmkit.bag.writer import BagWriter, TopicSpec, WriterOptions

SCHEMA = MessageDefinition("std_msgs/msg/String", "ros2msg", "string data\n")
OTHER = MessageDefinition("std_msgs/msg/Int32", "ros2msg", "int32 data\n")
LATCHED = QosProfile(depth=1, durability=Durability.TRANSIENT_LOCAL)

messages = st.lists(
    st.tuples(st.integers(0, 2), st.integers(0, 10**6), st.binary(max_size=300)),
    max_size=120,
)


def _write(
    path: Path, items: list[tuple[int, int, bytes]], chunk_bytes: int = 2048
) -> tuple[BagWriter, list[int]]:
    writer = BagWriter.create(path, WriterOptions(chunk_bytes=chunk_bytes, chunk_seconds=60.0))
    channels = [
        writer.add_topic(TopicSpec("/a", SCHEMA, (LATCHED,), "RIHS01_" + "ab" * 32)),
        writer.add_topic(TopicSpec("/b", SCHEMA)),
        writer.add_topic(TopicSpec("/c", OTHER, (QosProfile(), QosProfile(depth=5)))),
    ]
    for topic, t, data in items:
        writer.write(channels[topic], t, t + 1, data, now_ns=0, sequence=t)
    writer.close()
    return writer, channels


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(items=messages, chunk_bytes=st.integers(1024, 8192))
def test_files_read_back_in_log_time_order(
    tmp_path_factory: pytest.TempPathFactory, items: list[tuple[int, int, bytes]], chunk_bytes: int
) -> None:
    path = tmp_path_factory.mktemp("w") / "run.mcap"
    writer, _ = _write(path, items, chunk_bytes)
    recording = open_recording(writer.path)
    assert recording.complete
    assert recording.profile == "ros2"
    got = [
        (m.channel.topic, m.log_time_ns, m.publish_time_ns, m.data)
        for m in iter_messages(recording)
    ]
    order = sorted(range(len(items)), key=lambda i: (items[i][1], i))
    assert got == [
        ("/" + "abc"[items[i][0]], items[i][1], items[i][1] + 1, items[i][2]) for i in order
    ]
    assert recording.message_count == len(items)
    assert sum(recording.message_counts.values()) == len(items)
    assert len(recording.chunks) == writer.counts.chunks
    if items:
        assert recording.start_ns == min(t for _, t, _ in items)
        assert recording.end_ns == max(t for _, t, _ in items)
    # The mcap library reads the same file, summary and all.
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == len(items)
        assert sorted(m.data for _, _, m in reader.iter_messages()) == sorted(d for *_, d in items)


def test_channels_carry_schema_encoding_and_rosbag2_metadata(tmp_path: Path) -> None:
    writer, _ = _write(tmp_path / "run.mcap", [(0, 1, b"x")])
    channels = {c.topic: c for c in open_recording(writer.path).channels.values()}
    a = channels["/a"]
    assert (a.type_name, a.schema_encoding, a.message_encoding) == (
        "std_msgs/msg/String",
        "ros2msg",
        "cdr",
    )
    assert a.schema_text == "string data\n"
    assert a.metadata["topic_type_hash"] == "RIHS01_" + "ab" * 32
    assert a.offered_qos(writer.path) == (LATCHED,)
    assert decode_offered_qos(channels["/c"].metadata["offered_qos_profiles"], "x") == (
        QosProfile(),
        QosProfile(depth=5),
    )
    assert channels["/b"].offered_qos(writer.path) == ()


def test_chunks_close_when_full_and_when_old(tmp_path: Path) -> None:
    writer = BagWriter.create(
        tmp_path / "run.mcap", WriterOptions(chunk_bytes=4096, chunk_seconds=0.5)
    )
    channel = writer.add_topic(TopicSpec("/a", SCHEMA))
    writer.write(channel, 1, 1, b"x" * 100, now_ns=0)
    assert not writer.close_chunk_if_due(now_ns=499_999_999)
    assert writer.close_chunk_if_due(now_ns=500_000_000)
    assert writer.counts.chunks == 1
    assert not writer.close_chunk_if_due(now_ns=10**12)  # nothing open
    for i in range(100):
        writer.write(channel, 2 + i, 2 + i, b"y" * 100, now_ns=10**12)
    assert writer.counts.chunks == 1 + (100 * 131) // 4096
    # Closed chunks are in the file already, before any summary is written.
    assert open_recording(writer.path).message_count == writer.counts.messages_in_closed_chunks
    writer.close()
    assert open_recording(writer.path).message_count == 101


def test_a_file_cut_anywhere_keeps_every_complete_chunk(tmp_path: Path) -> None:
    items = [(i % 3, 1000 + i, bytes([i % 256]) * 40) for i in range(200)]
    writer, _ = _write(tmp_path / "run.mcap", items, chunk_bytes=1024)
    data = writer.path.read_bytes()
    cut_path = tmp_path / "cut.mcap"
    recovered_before = 0
    boundaries = set()
    for cut in range(0, len(data), 7):
        cut_path.write_bytes(data[:cut])
        try:
            recording = open_recording(cut_path)
        except NotMcapError:
            assert cut < 8
            continue
        except BagError as error:
            assert "header" in str(error)
            continue
        assert recording.truncation is not None
        got = [m.data for m in iter_messages(recording)]
        assert got == [d for *_, d in items[: len(got)]]  # a prefix: nothing out of place
        assert len(got) >= recovered_before  # more file, never fewer messages
        recovered_before = len(got)
        boundaries.add(len(got))
    assert recovered_before == len(items)  # only the summary was cut
    assert len(boundaries) >= writer.counts.chunks  # recovery happens chunk by chunk


def test_a_damaged_chunk_ends_what_is_recovered(tmp_path: Path) -> None:
    items = [(0, i, bytes([i]) * 50) for i in range(100)]
    writer, _ = _write(tmp_path / "run.mcap", items, chunk_bytes=1024)
    recording = open_recording(writer.path)
    second = recording.chunks[1]
    data = bytearray(writer.path.read_bytes())
    data[second.offset + 60] ^= 0xFF  # inside the compressed data of the second chunk
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    # A complete file is trusted until its messages are read.
    with pytest.raises(BagError, match=f"at byte {second.offset}"):
        list(iter_messages(open_recording(damaged)))
    # Without its summary, the scan stops at the damaged chunk.
    damaged.write_bytes(bytes(data[: recording.data_end]))
    cut = open_recording(damaged)
    assert cut.truncation is not None and cut.truncation.valid_bytes == second.offset
    assert [m.data for m in iter_messages(cut)] == [d for *_, d in items[: cut.message_count]]


def test_overlapping_chunks_are_merged_by_log_time(tmp_path: Path) -> None:
    writer = BagWriter.create(tmp_path / "run.mcap", WriterOptions(chunk_bytes=1024))
    channel = writer.add_topic(TopicSpec("/a", SCHEMA))
    times = [0, 10, 20, 30, 5, 15, 25, 35, 1, 2]
    for i, t in enumerate(times):
        writer.write(channel, t, t, bytes([i]), now_ns=0)
        if i in (3, 7):
            writer.close_chunk()
    writer.close()
    got = [m.log_time_ns for m in iter_messages(open_recording(writer.path))]
    assert got == sorted(times)


def test_not_mcap_files_are_told_apart(tmp_path: Path) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("hello, this is not a recording")
    with pytest.raises(NotMcapError, match="not an MCAP file"):
        open_recording(text)
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(NotMcapError):
        open_recording(tmp_path / "empty.mcap")
    with pytest.raises(BagError, match="no such file"):
        open_recording(tmp_path / "missing.mcap")
    with pytest.raises(BagError, match="is a directory"):
        open_recording(tmp_path)


def test_a_full_disk_is_one_clear_error(tmp_path: Path) -> None:
    fd = os.open("/dev/full", os.O_WRONLY)
    with pytest.raises(BagError) as caught:
        BagWriter(Path("/dev/full"), fd, WriterOptions())
    assert str(caught.value).startswith("/dev/full: cannot write: No space left on device")


def test_a_write_error_keeps_what_was_written_readable(tmp_path: Path) -> None:
    read_end, write_end = os.pipe()
    received = bytearray()

    def drain() -> None:
        while chunk := os.read(read_end, 65536):
            received.extend(chunk)
            if len(received) > 3000:
                break
        os.close(read_end)

    reader = threading.Thread(target=drain)
    reader.start()
    writer = BagWriter(tmp_path / "pipe.mcap", write_end, WriterOptions(chunk_bytes=1024))
    channel = writer.add_topic(TopicSpec("/a", SCHEMA))
    with pytest.raises(BagError) as caught:
        for i in range(10_000):
            writer.write(channel, i, i, os.urandom(200), now_ns=0)
    reader.join()
    message = str(caught.value)
    assert message.startswith(f"{tmp_path / 'pipe.mcap'}: cannot write: Broken pipe")
    assert f"({writer.counts.chunks} chunks" in message
    with pytest.raises(BagError):  # the writer stays stopped
        writer.write(channel, 0, 0, b"", now_ns=0)
    writer.close()  # closes the file without trying to write more
    kept = tmp_path / "kept.mcap"
    kept.write_bytes(bytes(received))
    recording = open_recording(kept)
    assert recording.truncation is not None
    # What the reader got is a prefix of what was written: every chunk that reached it
    # whole (possibly including the one whose index records failed to follow it).
    assert 0 < recording.message_count <= writer.counts.messages
    log_times = [m.log_time_ns for m in iter_messages(recording)]
    assert log_times == list(range(len(log_times)))
