"""Fuzzing the planner domains registry (config/planner_domains.yaml): every input reads
or gives a TmpError naming file, line and column, within 1 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import YAML_TOKENS, Corpus, FuzzCase, mutated, yaml_bombs
from tmkit.tmp.domains import read_registry
from tmkit.tmp.errors import TmpError

NAME = "fuzz_domains.yaml"


def corpus(workspace: Workspace) -> Corpus:
    files = sorted((workspace.root / "config").glob("planner_domains.yaml"))
    return Corpus(tuple((f"config/{p.name}", p.read_bytes()) for p in files), YAML_TOKENS)


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    bombs = yaml_bombs().map(
        lambda text: FuzzCase(((f"config/{NAME}", text.encode()),), f"config/{NAME}", "bomb")
    )
    return st.one_of(mutated(real, NAME), mutated(real, NAME), mutated(real, NAME), bombs)


def read(path: Path) -> object:
    return read_registry(path)


TARGET = Target("planner domains registry", TmpError, cases, read)

test_registry_seed_set = property_test(TARGET, 300, derandomize=True)
test_registry_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
