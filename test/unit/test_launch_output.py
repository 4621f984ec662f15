"""Node output: however the bytes arrive, the same lines come out, prefixed by name."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tmkit.launch.errors import LaunchError
from tmkit.launch.output import MAX_LINE_BYTES, LineBuffer, LogFiles, prefix_colours, prefixed


@given(st.lists(st.text(max_size=20).filter(lambda t: "\n" not in t and "\r" not in t)), st.data())
def test_lines_survive_any_chunking(lines: list[str], data: st.DataObject) -> None:
    blob = "".join(line + "\n" for line in lines).encode()
    cuts = sorted(data.draw(st.lists(st.integers(0, len(blob)), max_size=10)))
    buffer = LineBuffer()
    out: list[str] = []
    for start, end in zip([0, *cuts], [*cuts, len(blob)], strict=True):
        out += buffer.feed(blob[start:end])
    out += buffer.flush()
    assert out == lines


def test_unterminated_long_and_invalid_lines() -> None:
    buffer = LineBuffer()
    assert buffer.feed(b"partial") == []
    assert buffer.flush() == ["partial"] and buffer.flush() == []
    assert buffer.feed(b"bad \xff byte\r\n") == ["bad \ufffd byte"]
    pieces = buffer.feed(b"x" * (2 * MAX_LINE_BYTES + 5))
    assert [len(p) for p in pieces] == [MAX_LINE_BYTES, MAX_LINE_BYTES]
    assert buffer.flush() == ["xxxxx"]


def test_prefixes_and_colours() -> None:
    assert prefixed("scene", "hello") == "[scene] hello"
    colours = prefix_colours(["a", "b"])
    assert colours["a"] != colours["b"]
    line = prefixed("a", "hi", colours["a"])
    assert line.startswith(colours["a"] + "[a]") and line.endswith("\033[0m hi")


def test_log_files_get_a_file_per_node(tmp_path: Path) -> None:
    logs = LogFiles(tmp_path / "logs", ["a", "b"])
    logs.write("a", "one")
    logs.write("b", "two")
    logs.write("ghost", "ignored")
    logs.close()
    assert (tmp_path / "logs" / "a.log").read_text() == "one\n"
    assert (tmp_path / "logs" / "b.log").read_text() == "two\n"
    (tmp_path / "file").write_text("")
    with pytest.raises(LaunchError, match="cannot create the log directory"):
        LogFiles(tmp_path / "file" / "logs", ["a"])
