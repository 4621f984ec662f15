"""Absolute deadlines: on time, every deadline is one period after the last; late by
more than a period, the missed ones are skipped (counted), staying on the grid."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tmkit.control.deadline import DeadlineSchedule
from tmkit.control.errors import ControlError


def test_on_time_deadlines_are_a_grid() -> None:
    schedule = DeadlineSchedule(0.001, start=10.0)
    for i in range(1, 1000):
        now = schedule.deadline + 0.0002  # woke a little late each time
        assert schedule.advance(now) == pytest.approx(10.0 + (i + 1) * 0.001)
    assert schedule.missed == 0


@given(late=st.floats(0.0, 0.05))
def test_late_wakeups_skip_to_the_next_deadline_on_the_grid(late: float) -> None:
    schedule = DeadlineSchedule(0.001, start=0.0)
    now = schedule.deadline + late
    following = schedule.advance(now)
    assert following > now
    assert following - now <= 0.001 + 1e-12
    assert abs(following / 0.001 - round(following / 0.001)) < 1e-6
    assert schedule.missed == max(0, round((following - 0.001) / 0.001) - 1)


def test_sleep_time_leaves_the_busy_wait() -> None:
    schedule = DeadlineSchedule(0.001, start=0.0)
    assert schedule.sleep_time(0.0, 0.0002) == pytest.approx(0.0008)
    assert schedule.sleep_time(0.01, 0.0002) == 0.0
    with pytest.raises(ControlError):
        DeadlineSchedule(0.0, start=0.0)
