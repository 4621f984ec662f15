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
    ("text", "message"),
    [
        ("graph: g.yaml\nstages: [dance]\n", "'stages' must list stage names"),
        ("graph: g.yaml\nstages: [scene]\ncolour: red\n", "unknown key(s): colour"),
        ("stages: [scene]\n", "'graph' must name a graph file"),
        ("graph: g.yaml\nstages: [plan]\n", "the stages plan/execute need a 'plan' request"),
        ("- a\n", "the file holds no mapping"),
        ("graph: [\n", "cannot read the demo description"),
        (
            "graph: g.yaml\nstages: [scene]\nplacement_tolerance: -1\n",
            "'placement_tolerance' is -1",
        ),
        ("graph: g.yaml\nstages: [scene]\nup_timeout: .nan\n", "'up_timeout' is nan"),
        (
            "graph: g.yaml\nstages: [plan]\nplan: {domain: d, timeout: soon}\n",
            "'timeout' is 'soon'",
        ),
    ],
)
def test_malformed_demos_name_the_file_and_problem(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "d.yaml").write_text(text)
    with pytest.raises(DemoError) as info:
        read_demo(tmp_path, "d")
    assert str(tmp_path / "d.yaml") in str(info.value)
    assert message in str(info.value)


def test_an_unknown_demo_lists_the_shipped_ones() -> None:
    with pytest.raises(DemoError, match=r"expected one of: .*scene"):
        read_demo(CONFIG, "no-such-demo")


def test_the_placement_tolerance_defaults_to_one_centimetre(tmp_path: Path) -> None:
    (tmp_path / "d.yaml").write_text("graph: g.yaml\nstages: [scene]\n")
    assert read_demo(tmp_path, "d").placement_tolerance == 0.01
    (tmp_path / "e.yaml").write_text("graph: g.yaml\nstages: [scene]\nplacement_tolerance: 0.005\n")
    assert read_demo(tmp_path, "e").placement_tolerance == 0.005
