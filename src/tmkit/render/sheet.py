"""A contact sheet of a run's key frames, in the manner of the TMKit paper's Fig. 9: a grid of
pictures, each lettered and captioned with what happens there ("(b) PICK-UP glass_1 shelf
0 1", "grasp glass_1 (end_effector_grasp) · 4.2 s").

The sheet is a Pillow image: pictures scaled to ``tile_width`` (keeping their aspect), in
rows of ``columns``, each with a caption of two lines below it, on a white page. Text is
drawn with Pillow's built-in scalable font, so sheets look the same on every machine.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.render.errors import RenderError
from tmkit.render.timeline import KeyFrame, KeyKind

Image = npt.NDArray[np.uint8]


@dataclass(frozen=True)
class SheetLayout:
    """Columns of the grid, width of each picture (px), caption font size (px) and the
    space around pictures (px)."""

    columns: int = 4
    tile_width: int = 400
    font_size: int = 15
    padding: int = 10

    def __post_init__(self) -> None:
        if self.columns < 1 or self.tile_width < 16 or self.font_size < 6 or self.padding < 0:
            raise RenderError(
                f"contact sheet layout {self}",
                expected="columns >= 1, tile_width >= 16, font_size >= 6, padding >= 0",
            )


def letter(index: int) -> str:
    """``a``, ``b``, ... ``z``, ``aa``, ``ab``, ... for 0, 1, ..."""
    text = ""
    index += 1
    while index > 0:
        index, rest = divmod(index - 1, 26)
        text = chr(ord("a") + rest) + text
    return text


def captions(key_frames: Sequence[KeyFrame]) -> list[tuple[str, str]]:
    """Two caption lines per key frame: ``(a) label``, and the grasp or release with the
    time (only the time for the initial and final states, whose label says it all)."""
    lines = []
    for i, key in enumerate(key_frames):
        detail = f"{key.time:.1f} s"
        if key.kind in (KeyKind.GRASP, KeyKind.RELEASE):
            detail = f"{key.event} · {detail}"
        lines.append((f"({letter(i)}) {key.label}", detail))
    return lines


def _fit(draw: Any, text: str, font: Any, width: int) -> str:
    """``text``, cut with an ellipsis to fit ``width`` pixels."""
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…"


def contact_sheet(
    pictures: Sequence[Image], lines: Sequence[tuple[str, str]], layout: SheetLayout
) -> Any:
    """The sheet (a Pillow RGB image) of ``pictures`` with their caption ``lines``."""
    from PIL import Image as PILImage
    from PIL import ImageDraw, ImageFont

    if not pictures or len(pictures) != len(lines):
        raise RenderError(
            f"a contact sheet of {len(pictures)} pictures and {len(lines)} captions",
            expected="one caption per picture, at least one picture",
        )
    height, width = pictures[0].shape[:2]
    tile_w = layout.tile_width
    tile_h = max(1, round(height * tile_w / width))
    font = ImageFont.load_default(size=layout.font_size)
    line_h = math.ceil(layout.font_size * 1.35)
    cell_w = tile_w + layout.padding
    cell_h = tile_h + 2 * line_h + layout.padding
    columns = min(layout.columns, len(pictures))
    rows = math.ceil(len(pictures) / columns)
    sheet = PILImage.new(
        "RGB", (columns * cell_w + layout.padding, rows * cell_h + layout.padding), "white"
    )
    draw = ImageDraw.Draw(sheet)
    for i, (picture, (title, detail)) in enumerate(zip(pictures, lines, strict=True)):
        x = layout.padding + (i % columns) * cell_w
        y = layout.padding + (i // columns) * cell_h
        tile = PILImage.fromarray(picture).resize((tile_w, tile_h), PILImage.Resampling.LANCZOS)
        sheet.paste(tile, (x, y))
        draw.rectangle((x - 1, y - 1, x + tile_w, y + tile_h), outline=(160, 160, 160))
        draw.text((x, y + tile_h + 3), _fit(draw, title, font, tile_w), fill="black", font=font)
        draw.text(
            (x, y + tile_h + 3 + line_h),
            _fit(draw, detail, font, tile_w),
            fill=(90, 90, 90),
            font=font,
        )
    return sheet
