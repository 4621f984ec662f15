"""The recorder's writer thread writes what it is handed in order, closes the file on
stop, and after a write error keeps the error, drops the rest and still closes."""

from __future__ import annotations

import os
from pathlib import Path

from tmkit_bag.writer_thread import WriterThread

from tmkit.bag import BagWriter, MessageDefinition, TopicSpec, WriterOptions, open_recording
from tmkit.bag.reader import iter_messages

STRING = MessageDefinition("std_msgs/msg/String", "ros2msg", "string data\n")


def test_batches_are_written_in_order_and_the_file_closes(tmp_path: Path) -> None:
    writer = BagWriter.create(tmp_path / "run.mcap", WriterOptions(chunk_bytes=2048))
    thread = WriterThread(writer)
    thread.add_topic(0, TopicSpec("/a", STRING))
    thread.add_topic(1, TopicSpec("/b", STRING))
    sent = []
    for batch_index in range(50):
        batch = [
            (i % 2, batch_index * 10 + i, 0, batch_index * 10 + i, bytes([i]) * 30)
            for i in range(10)
        ]
        sent += batch
        thread.add_messages(batch)
    assert thread.stop(timeout_s=30) is None
    recording = open_recording(writer.path)
    assert recording.complete
    got = [(m.channel.topic, m.log_time_ns, m.sequence, m.data) for m in iter_messages(recording)]
    assert got == [("/" + "ab"[t], log, seq, data) for t, log, _, seq, data in sent]


def test_a_write_error_is_kept_and_the_rest_dropped(tmp_path: Path) -> None:
    read_end, write_end = os.pipe()
    # The header goes into the pipe's buffer; then its reader goes away. (A reader that
    # took "the header" with one read and closed could take only the magic bytes, which
    # are written first, and the header's own write then failed in the constructor.)
    writer = BagWriter(tmp_path / "pipe.mcap", write_end, WriterOptions(chunk_bytes=1024))
    os.close(read_end)
    thread = WriterThread(writer)
    thread.add_topic(0, TopicSpec("/a", STRING))
    for i in range(20):
        thread.add_messages([(0, i, 0, i, os.urandom(400))])
    failure = thread.stop(timeout_s=30)
    assert failure is not None
    assert str(failure).startswith(f"{tmp_path / 'pipe.mcap'}: cannot write: Broken pipe")
    assert thread.failure is failure
    assert thread.dropped > 0
