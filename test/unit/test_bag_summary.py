"""``tmkit mcap info``: topics, types, counts, duration, compression and chunks; one
clear message (and exit 1) for a missing, non-MCAP or truncated file, never a
traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from tmkit.bag.definitions import MessageDefinition
from tmkit.bag.qos import Durability, QosProfile
from tmkit.bag.summary import format_summary, summarize
from tmkit.bag.writer import BagWriter, TopicSpec, WriterOptions
from tmkit.cli.main import main

STRING = MessageDefinition("std_msgs/msg/String", "ros2msg", "string data\n")


def _recording(path: Path) -> Path:
    writer = BagWriter.create(path, WriterOptions(chunk_bytes=1024, compression="lz4"))
    latched = writer.add_topic(
        TopicSpec(
            "/robot_description", STRING, (QosProfile(durability=Durability.TRANSIENT_LOCAL),)
        )
    )
    states = writer.add_topic(TopicSpec("/joint_states", STRING, (QosProfile(),)))
    writer.write(latched, 1_000_000_000, 0, b"urdf", now_ns=0)
    for i in range(300):
        writer.write(states, 1_000_000_000 + i * 10_000_000, 0, bytes(40), now_ns=0)
    writer.close()
    return writer.path


def test_summary_counts_topics_duration_and_chunks(tmp_path: Path) -> None:
    summary = summarize(_recording(tmp_path / "run.mcap"))
    assert [(t.topic, t.type_name, t.message_count, t.latched) for t in summary.topics] == [
        ("/joint_states", "std_msgs/msg/String", 300, False),
        ("/robot_description", "std_msgs/msg/String", 1, True),
    ]
    assert summary.message_count == 301
    assert summary.duration_s == pytest.approx(2.99)
    assert summary.chunk_count > 1
    assert summary.compression == (("lz4", summary.chunk_count),)
    text = format_summary(summary)
    assert "duration:    2.990 s" in text
    assert "/robot_description" in text and "(latched)" in text
    assert f"chunks:      {summary.chunk_count} (lz4: {summary.chunk_count})" in text


def test_info_prints_the_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _recording(tmp_path / "run.mcap")
    assert main(["mcap", "info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "messages:    301" in out
    assert "/joint_states" in out


def test_info_on_a_truncated_file_says_what_was_recovered(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = _recording(tmp_path / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["mcap", "info", str(cut)]) == 1
    captured = capsys.readouterr()
    assert "recovered:" in captured.out
    assert "truncated" in captured.err and "recoverable" in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda p: None, "no such file"),
        (lambda p: p.write_text("{}"), "not an MCAP file"),
        (lambda p: p.mkdir(), "is a directory"),
        (lambda p: p.write_bytes(b"\x89MCAP0\r\n\x01"), "header record is missing or damaged"),
    ],
)
def test_info_on_bad_files_is_one_clear_message(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: object, fragment: str
) -> None:
    path = tmp_path / "x.mcap"
    make(path)  # type: ignore[operator]
    assert main(["mcap", "info", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"tmkit mcap: error: {path}: ")
    assert fragment in err
    assert "Traceback" not in err
