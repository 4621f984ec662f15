"""Fuzzing the launch graph YAML (config/graphs/*.yaml): every input reads or gives a LaunchError
naming file, line and column, within 1 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import YAML_TOKENS, Corpus, FuzzCase, mutated, yaml_bombs
from tmkit.launch.errors import LaunchError
from tmkit.launch.graph_file import read_graph

NAME = "fuzz.yaml"


def corpus(workspace: Workspace) -> Corpus:
    files = sorted((workspace.root / "config/graphs").glob("*.yaml"))
    return Corpus(tuple((f"config/graphs/{p.name}", p.read_bytes()) for p in files), YAML_TOKENS)


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    bombs = yaml_bombs().map(
        lambda text: FuzzCase(
            ((f"config/graphs/{NAME}", text.encode()),), f"config/graphs/{NAME}", "bomb"
        )
    )
    return st.one_of(mutated(real, NAME), mutated(real, NAME), mutated(real, NAME), bombs)


def read(path: Path) -> object:
    return read_graph(path)


TARGET = Target("launch graph YAML", LaunchError, cases, read)

test_launch_seed_set = property_test(TARGET, 250, derandomize=True)
test_launch_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
