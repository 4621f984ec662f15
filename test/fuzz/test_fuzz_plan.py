"""Fuzzing plan files (the .tmp text format of tmkit.plan): every input reads or gives a
PlanError naming file, line and column, within 1 s."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import strategies as st

from fuzz.harness import Target, Workspace, property_test
from fuzz.strategies import DEPTHS, Corpus, FuzzCase, mutated, numbers
from tmkit.plan import PlanError, read_plan

TOKENS = (
    *("a ", "m ", "p ", "r ", "\t", " ", "\n", "#", "# Semantics: x", "# Goal Scene:", "m\n"),
    *("p\n", "r a\n", "r a b c\n", "a\n", "x", "m a a\n", "m head_pan\np 0\n", "right_s0"),
)


def corpus(workspace: Workspace) -> Corpus:
    files = sorted((workspace.root / "corpus").glob("*.tmp"))
    return Corpus(tuple((f"corpus/{p.name}", p.read_bytes()) for p in files), TOKENS)


_NUMBER = numbers()
_COUNTS = st.sampled_from([1, 2, 7, 100, 3000])
_ROWS = st.sampled_from([1, 2, 10, 1000])


@st.composite
def generated(draw: st.DrawFn) -> FuzzCase:
    """Motions with hostile numbers, very many variables or waypoints, long lines."""
    n = _NUMBER
    count = draw(_COUNTS)
    rows = min(draw(_ROWS), 30_000 // count)
    variables = " ".join(f"v{i}" for i in range(count))
    row = "p " + " ".join(draw(n) for _ in range(min(count, 8))) + " 0" * max(0, count - 8)
    text = f"m {variables}\n" + (row + "\n") * rows
    text += "a " + "X " * draw(DEPTHS) + "\n"
    return FuzzCase((("corpus/generated.tmp", text.encode()),), "corpus/generated.tmp",
                    f"{count} variables, {rows} waypoints")  # fmt: skip


def cases(workspace: Workspace) -> st.SearchStrategy[FuzzCase]:
    real = corpus(workspace)
    return st.one_of(mutated(real, "fuzz.tmp"), mutated(real, "fuzz.tmp"), generated())


def read(path: Path) -> object:
    return read_plan(path)


TARGET = Target("plan files", PlanError, cases, read)

test_plan_seed_set = property_test(TARGET, 300, derandomize=True)
test_plan_long_run = pytest.mark.slow(property_test(TARGET, 100_000, derandomize=False))
