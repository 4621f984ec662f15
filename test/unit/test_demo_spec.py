"""Demo descriptions: the shipped ones read, and malformed ones get clear errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from tmkit.demo.spec import DemoError, available_demos, read_demo

CONFIG = Path(__file__).resolve().parents[2] / "config" / "demos"


@pytest.mark.parametrize("name", available_demos(CONFIG))
def test_every_shipped_demo_reads_and_names_an_existing_graph(name: str) -> None:
    spec = read_demo(CONFIG, name)
    assert spec.graph.is_file()
    assert spec.stages


def test_out_is_substituted_in_parameters(tmp_path: Path) -> None:
    (tmp_path / "d.yaml").write_text(
        "graph: g.yaml\nstages: [scene]\nparameters: {recorder: {output: '{out}/r.mcap'}}\n"
    )
    spec = read_demo(tmp_path, "d")
    assert spec.node_parameters(Path("/x")) == {"recorder": {"output": "/x/r.mcap"}}


@pytest.mark.parametrize(
    ("text", "message", "where"),
    [
        ("graph: g.yaml\nstages: [dance]\n", "unknown stage 'dance'", (2, 10)),
        ("graph: g.yaml\nstages: [scene]\ncolour: red\n", "unknown key 'colour'", (3, 1)),
        ("stages: [scene]\n", "'graph' must name a graph file", (1, 1)),
        ("graph: g.yaml\nstages: [plan]\n", "the stages plan/execute need a 'plan'", (2, 9)),
        ("- a\n", "the demo description must be a mapping", (1, 1)),
        ("graph: [\n", "malformed YAML", (2, 1)),
        ("graph: g.yaml\nplacement_tolerance: -1\n", "'placement_tolerance' is '-1'", (2, 22)),
        ("graph: g.yaml\nstages: [scene]\nup_timeout: .nan\n", "must be a finite number", (3, 13)),
        (
            "graph: g.yaml\nstages: [plan]\nplan: {domain: d, timeout: soon}\n",
            "'timeout' is 'soon'",
            (3, 28),
        ),
        ("graph: g.yaml\nplan: {problem: p}\n", "'plan' has no 'domain'", (2, 7)),
        ("graph: g.yaml\nparameters: {scene: {a: [1, x]}}\n", "mixes int, str", (2, 25)),
        ("", "the demo description is empty", (1, 1)),
    ],
)
def test_malformed_demos_name_file_line_and_column(
    tmp_path: Path, text: str, message: str, where: tuple[int, int]
) -> None:
    (tmp_path / "d.yaml").write_text(text)
    with pytest.raises(DemoError) as info:
        read_demo(tmp_path, "d")
    assert message in str(info.value)
    location = info.value.location
    assert location is not None and location.file == str(tmp_path / "d.yaml")
    assert (location.line, location.column) == where


# Regressions found by fuzzing (test/fuzz/test_fuzz_demo.py): these raised raw Python
# errors (RecursionError, TypeError) or took seconds.
@pytest.mark.parametrize(
    "text",
    [
        "[" * 3000 + "]" * 3000,
        "graph: g\nplan: {domain: x, 1: 2, a: 3}\n",
        "graph: g\n1: 2\na: 3\n",
        "graph: g\nup_timeout: [1]\n",
    ],
)
def test_hostile_demos_give_a_located_demo_error(tmp_path: Path, text: str) -> None:
    (tmp_path / "d.yaml").write_text(text)
    with pytest.raises(DemoError) as info:
        read_demo(tmp_path, "d")
    assert info.value.location is not None


def test_a_demo_that_is_not_utf8_names_line_and_column(tmp_path: Path) -> None:
    (tmp_path / "d.yaml").write_bytes(b"graph: g.yaml\ndescription: caf\xe9\n")
    with pytest.raises(DemoError, match="not valid UTF-8") as info:
        read_demo(tmp_path, "d")
    assert info.value.location is not None and info.value.location.line == 2


def test_lists_become_parameter_arrays(tmp_path: Path) -> None:
    (tmp_path / "d.yaml").write_text("graph: g.yaml\nparameters: {scene: {files: ['{out}/a']}}\n")
    spec = read_demo(tmp_path, "d")
    assert spec.node_parameters(Path("/x")) == {"scene": {"files": ("/x/a",)}}


def test_an_unknown_demo_lists_the_shipped_ones() -> None:
    with pytest.raises(DemoError, match=r"expected one of: .*scene"):
        read_demo(CONFIG, "no-such-demo")


def test_the_placement_tolerance_defaults_to_one_centimetre(tmp_path: Path) -> None:
    (tmp_path / "d.yaml").write_text("graph: g.yaml\nstages: [scene]\n")
    assert read_demo(tmp_path, "d").placement_tolerance == 0.01
    (tmp_path / "e.yaml").write_text("graph: g.yaml\nstages: [scene]\nplacement_tolerance: 0.005\n")
    assert read_demo(tmp_path, "e").placement_tolerance == 0.005
