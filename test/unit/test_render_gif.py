"""Animated GIFs written frame by frame: every frame reads back as the input mapped to the
one palette, unchanged frames lengthen the one before, delays are whole hundredths of a
second, and frames of another size or an empty video are refused."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from tmkit.render.errors import RenderError
from tmkit.render.gif import GifWriter, delay_centiseconds, palette_of


def _frames(seed: int, count: int, size: tuple[int, int] = (48, 32)) -> list[np.ndarray]:
    """Frames of a coloured square moving over a banded gradient (64 colours: fewer than a
    palette holds), some repeated."""
    rng = np.random.default_rng(seed)
    w, h = size
    base = np.zeros((h, w, 3), dtype=np.uint8)
    base[..., 0] = (np.linspace(0, 7.99, w).astype(np.uint8) * 32)[None, :]
    base[..., 2] = (np.linspace(7.99, 0, h).astype(np.uint8) * 32)[:, None]
    frames, x, y = [], 0, 0
    for _ in range(count):
        if rng.random() < 0.7:  # else the frame repeats
            x, y = int(rng.integers(0, w - 8)), int(rng.integers(0, h - 8))
        frame = base.copy()
        frame[y : y + 8, x : x + 8] = (20, 220, 30)
        frames.append(frame)
    return frames


def _encode(frames: list[np.ndarray], fps: float) -> tuple[bytes, object]:
    palette = palette_of(frames[:3])
    stream = io.BytesIO()
    writer = GifWriter(stream, palette, fps)
    for frame in frames:
        writer.add(frame)
    writer.close()
    assert writer.frames == len(frames)
    return stream.getvalue(), palette


def _read(data: bytes) -> list[tuple[np.ndarray, int]]:
    image = Image.open(io.BytesIO(data))
    out = []
    for i in range(image.n_frames):
        image.seek(i)
        out.append((np.array(image.convert("RGB")), int(image.info["duration"])))
    return out


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), count=st.integers(1, 25), fps=st.sampled_from([5.0, 10.0, 15.0]))
def test_frames_read_back_as_the_palette_maps_them(seed: int, count: int, fps: float) -> None:
    frames = _frames(seed, count)
    data, palette = _encode(frames, fps)
    expected = [
        np.array(
            Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE).convert("RGB")
        )
        for f in frames
    ]
    # consecutive equal frames become one longer frame
    runs: list[tuple[np.ndarray, int]] = []
    for picture in expected:
        if runs and np.array_equal(runs[-1][0], picture):
            runs[-1] = (runs[-1][0], runs[-1][1] + 1)
        else:
            runs.append((picture, 1))
    got = _read(data)
    assert len(got) == len(runs)
    delay = delay_centiseconds(fps) * 10
    for (picture, duration), (want, repeats) in zip(got, runs, strict=True):
        assert np.array_equal(picture, want)
        assert duration == repeats * delay
    assert sum(d for _, d in got) == len(frames) * delay


def test_the_palette_keeps_colours_close() -> None:
    frames = _frames(7, 10)
    data, _ = _encode(frames, 10.0)
    shown = [p for p, duration in _read(data) for _ in range(duration // 100)]
    assert len(shown) == len(frames)
    error = np.mean([np.abs(p.astype(int) - f).mean() for p, f in zip(shown, frames, strict=True)])
    assert error < 0.5  # mean error per channel, of 255: every colour has its entry


def test_the_file_loops_and_encoding_is_deterministic() -> None:
    frames = _frames(3, 12)
    first, _ = _encode(frames, 10.0)
    second, _ = _encode(frames, 10.0)
    assert first == second
    assert Image.open(io.BytesIO(first)).info["loop"] == 0


@pytest.mark.parametrize(
    ("fps", "centiseconds"), [(10.0, 10), (15.0, 7), (25.0, 4), (100.0, 2), (1.0, 100)]
)
def test_delays_are_whole_hundredths(fps: float, centiseconds: int) -> None:
    assert delay_centiseconds(fps) == centiseconds


def test_frames_of_another_size_are_refused() -> None:
    frames = _frames(1, 2)
    writer = GifWriter(io.BytesIO(), palette_of(frames), 10.0)
    writer.add(frames[0])
    with pytest.raises(RenderError, match="frames of one size"):
        writer.add(np.zeros((10, 10, 3), dtype=np.uint8))


def test_a_video_needs_frames() -> None:
    with pytest.raises(RenderError, match="at least one frame"):
        GifWriter(io.BytesIO(), palette_of(_frames(1, 1)), 10.0).close()
    with pytest.raises(RenderError, match="no pictures"):
        palette_of([])
