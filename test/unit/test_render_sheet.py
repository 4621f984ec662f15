"""Contact sheets: a grid of the key frames in rows of the layout's columns, each picture
scaled to the tile width and captioned "(a) label" and what happens when; long captions
are cut to fit; bad layouts and mismatched captions are refused."""

from __future__ import annotations

import numpy as np
import pytest

from tmkit.render.errors import RenderError
from tmkit.render.sheet import SheetLayout, captions, contact_sheet, letter
from tmkit.render.timeline import KeyFrame, KeyKind


def _pictures(count: int, size: tuple[int, int] = (64, 48)) -> list[np.ndarray]:
    w, h = size
    return [np.full((h, w, 3), 40 + 13 * i, dtype=np.uint8) for i in range(count)]


def test_letters_count_like_columns_of_a_spreadsheet() -> None:
    assert [letter(i) for i in (0, 1, 25, 26, 27, 51, 52, 701, 702)] == [
        "a",
        "b",
        "z",
        "aa",
        "ab",
        "az",
        "ba",
        "zz",
        "aaa",
    ]


def test_captions_say_the_action_and_what_happens() -> None:
    keys = [
        KeyFrame(0.0, KeyKind.INITIAL, "initial state"),
        KeyFrame(4.25, KeyKind.GRASP, "PICK-UP glass_1 shelf 0 1", "glass_1", "end_effector_grasp"),
        KeyFrame(9.0, KeyKind.RELEASE, "PUT-DOWN glass_1 table 1 1", "glass_1", "table"),
        KeyFrame(12.0, KeyKind.FINAL, "final state"),
    ]
    assert captions(keys) == [
        ("(a) initial state", "0.0 s"),
        ("(b) PICK-UP glass_1 shelf 0 1", "grasp glass_1 (end_effector_grasp) · 4.2 s"),
        ("(c) PUT-DOWN glass_1 table 1 1", "release glass_1 (table) · 9.0 s"),
        ("(d) final state", "12.0 s"),
    ]


@pytest.mark.parametrize(
    ("count", "columns", "grid"), [(1, 4, (1, 1)), (6, 4, (4, 2)), (14, 4, (4, 4)), (5, 2, (2, 3))]
)
def test_the_grid_holds_every_picture(count: int, columns: int, grid: tuple[int, int]) -> None:
    layout = SheetLayout(columns=columns, tile_width=100, font_size=12, padding=6)
    lines = [(f"({letter(i)}) step", "detail") for i in range(count)]
    sheet = contact_sheet(_pictures(count), lines, layout)
    tile_h = round(48 * 100 / 64)
    line_h = int(np.ceil(12 * 1.35))
    assert sheet.size == (
        grid[0] * (100 + 6) + 6,
        grid[1] * (tile_h + 2 * line_h + 6) + 6,
    )
    pixels = np.array(sheet)
    for i in range(count):  # each tile is its picture's grey, each caption has dark text
        x = 6 + (i % grid[0]) * 106
        y = 6 + (i // grid[0]) * (tile_h + 2 * line_h + 6)
        assert abs(int(pixels[y + tile_h // 2, x + 50, 0]) - (40 + 13 * i)) <= 1
        caption = pixels[y + tile_h + 2 : y + tile_h + 2 * line_h, x : x + 100]
        assert (caption.min(axis=2) < 100).sum() > 20


def test_long_captions_are_cut_to_the_tile() -> None:
    layout = SheetLayout(columns=1, tile_width=80, font_size=12, padding=0)
    long = ("(a) " + "PICK-UP very_long_object_name " * 5, "x")
    sheet = np.array(contact_sheet(_pictures(1), [long], layout))
    assert sheet.shape[1] == 80  # nothing drawn beyond the tile: the page is the tile wide


def test_sheets_are_deterministic() -> None:
    lines = [("(a) initial state", "0.0 s"), ("(b) PICK-UP a b 0 0", "grasp a (g) · 1.0 s")]
    first = np.array(contact_sheet(_pictures(2), lines, SheetLayout()))
    assert np.array_equal(first, np.array(contact_sheet(_pictures(2), lines, SheetLayout())))


def test_bad_inputs_are_refused() -> None:
    with pytest.raises(RenderError, match="one caption per picture"):
        contact_sheet(_pictures(2), [("a", "b")], SheetLayout())
    with pytest.raises(RenderError, match="one caption per picture"):
        contact_sheet([], [], SheetLayout())
    with pytest.raises(RenderError, match="columns >= 1"):
        SheetLayout(columns=0)
