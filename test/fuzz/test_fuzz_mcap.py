"""Fuzzing MCAP reading (tmkit.bag.reader): truncated and corrupted recordings (chunks,
lengths, the summary) open and give their readable messages, or a BagError naming the
file, within 1 s. The recordings are written by the recorder's own writer."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import Corpus, FuzzCase, mutated
from tmkit.bag.definitions import MessageDefinition
from tmkit.bag.errors import BagError
from tmkit.bag.reader import iter_messages, open_recording
from tmkit.bag.writer import BagWriter, TopicSpec, WriterOptions

NAME = "fuzz.mcap"
STRING = MessageDefinition("std_msgs/msg/String", "ros2msg", "string data\n")
HEADER = MessageDefinition("std_msgs/msg/Header", "ros2msg", "int32 sec\nuint32 nanosec\n")
EXTREMES = tuple(
    struct.pack(form, value)
    for form, values in (("<I", (0, 2**32 - 1)), ("<Q", (0, 2**63, 2**64 - 1)))
    for value in values
)


def _record(path: Path, compression: str) -> bytes:
    writer = BagWriter.create(path, WriterOptions(compression=compression, chunk_bytes=1024))
    text = writer.add_topic(TopicSpec("/chatter", STRING))
    stamp = writer.add_topic(TopicSpec("/stamps", HEADER))
    for i in range(120):
        data = struct.pack("<I", 9) + b"message %d\x00" % (i % 10)
        writer.write(text if i % 3 else stamp, 1_000_000 * i, 1_000_000 * i, data, i)
    writer.close()
    return path.read_bytes()


def corpus(workspace: Workspace) -> Corpus:
    if "mcap" not in workspace.scratch:
        files = []
        for compression in ("zstd", "lz4", "none"):
            name = f"corpus/recording-{compression}.mcap"
            files.append((name, _record(workspace.root / name, compression)))
        workspace.scratch["mcap"] = Corpus(tuple(files), extra=EXTREMES)
    corpus = workspace.scratch["mcap"]
    assert isinstance(corpus, Corpus)
    return corpus


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    return mutated(corpus(workspace), NAME)


def read(path: Path) -> int:
    recording = open_recording(path)
    return sum(1 for _ in iter_messages(recording))


TARGET = Target("MCAP reading", BagError, cases, read, located="file")

test_mcap_seed_set = property_test(TARGET, 250, derandomize=True)
test_mcap_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
