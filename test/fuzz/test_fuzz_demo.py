"""Fuzzing the demo spec (config/demos/*.yaml): every input reads or gives a DemoError
naming file, line and column, within 1 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import YAML_TOKENS, Corpus, FuzzCase, mutated, yaml_bombs
from tmkit.demo.spec import DemoError, read_demo

NAME = "fuzz.yaml"


def corpus(workspace: Workspace) -> Corpus:
    files = sorted((workspace.root / "config/demos").glob("*.yaml"))
    return Corpus(tuple((f"config/demos/{p.name}", p.read_bytes()) for p in files), YAML_TOKENS)


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    bombs = yaml_bombs().map(
        lambda text: FuzzCase(
            ((f"config/demos/{NAME}", text.encode()),), f"config/demos/{NAME}", "bomb"
        )
    )
    return st.one_of(mutated(real, NAME), mutated(real, NAME), mutated(real, NAME), bombs)


def read(path: Path) -> object:
    return read_demo(path.parent, path.stem)


TARGET = Target("demo spec", DemoError, cases, read)

test_demo_seed_set = property_test(TARGET, 250, derandomize=True)
test_demo_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
