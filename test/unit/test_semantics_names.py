"""Mangled names: parts joined with ``__`` split back into the same parts (integers as
int), actions shown with their parts, and the grid discretization's rounding."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tmkit.semantics import action_text, grid_index, mangle, unmangle
from tmkit.semantics.names import round_half_away

WORD = st.from_regex(r"[a-z][a-z0-9_]*[a-z0-9]", fullmatch=True).filter(lambda w: "__" not in w)


@given(st.lists(st.one_of(WORD, st.integers(-1000, 1000)), min_size=1, max_size=5))
def test_unmangle_inverts_mangle(parts: list[str | int]) -> None:
    assert list(unmangle(mangle(*parts))) == parts


def test_the_original_location_names() -> None:
    assert mangle("front_table", 0, -1) == "front_table__0__-1"
    assert unmangle("front_table__0__-1") == ("front_table", 0, -1)
    assert unmangle("block_a") == ("block_a",)


def test_actions_show_mangled_arguments_split() -> None:
    text = action_text("PUT-DOWN", ("block_a", "front_table__-2__3"))
    assert text == "PUT-DOWN block_a front_table -2 3"
    assert action_text("HANDEMPTY", ()) == "HANDEMPTY"


@pytest.mark.parametrize(
    ("value", "expected"),
    [(0.5, 1), (-0.5, -1), (1.5, 2), (2.5, 3), (-2.5, -3), (0.49, 0), (-1.49, -1), (0.0, 0)],
)
def test_halves_round_away_from_zero(value: float, expected: int) -> None:
    assert round_half_away(value) == expected


@given(st.integers(-50, 50), st.floats(-0.049, 0.049))
def test_a_point_near_a_cell_centre_is_in_that_cell(cell: int, offset: float) -> None:
    assert grid_index(cell * 0.1 + offset, 0.1) == cell
