"""Replay timing: recorded durations divided by the rate, from the start offset."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tmkit.bag.errors import BagError
from tmkit.bag.playback import PlaybackOptions, Timeline

times = st.integers(0, 10**15)
rates = st.floats(0.01, 100.0)


@given(times, times, rates, st.integers(0, 10**12), st.integers(0, 10**12))
def test_durations_scale_by_the_rate(start: int, wall: int, rate: float, a: int, b: int) -> None:
    t = Timeline(start, wall, rate)
    assert t.wall_time(start) == wall
    lo, hi = sorted((a, b))
    assert t.wall_time(start + hi) - t.wall_time(start + lo) == pytest.approx(
        (hi - lo) / rate, abs=2
    )
    assert t.wall_time(start + lo) <= t.wall_time(start + hi)


@given(times, times, rates, st.integers(0, 10**12))
def test_clock_follows_recorded_time(start: int, wall: int, rate: float, elapsed: int) -> None:
    t = Timeline(start, wall, rate)
    recorded = t.recorded_time(wall + elapsed)
    assert recorded == pytest.approx(start + elapsed * rate, abs=2)
    assert t.recorded_time(wall - 5) == start  # never before the pass starts
    assert abs(t.wall_time(recorded) - (wall + elapsed)) <= 2 + 1 / rate


def test_start_offset_moves_the_first_played_time() -> None:
    assert PlaybackOptions(start_offset_s=1.5).first_played_ns(10) == 1_500_000_010


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"rate": 0.0}, "rate is 0.0"),
        ({"rate": float("nan")}, "rate is nan"),
        ({"start_offset_s": -1.0}, "start_offset is -1.0"),
    ],
)
def test_bad_options_are_errors(kwargs: dict[str, float], fragment: str) -> None:
    with pytest.raises(BagError, match=fragment):
        PlaybackOptions(**kwargs)  # type: ignore[arg-type]
