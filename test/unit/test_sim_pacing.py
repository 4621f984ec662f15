"""Pacing to the wall clock with times given in: steps fall due at the timestep times
the rate, a stall re-anchors instead of bursting, the meter measures the factor."""

from __future__ import annotations

import pytest

from tmkit.sim import SimError
from tmkit.sim.pacing import Pacer, RateMeter


def test_steps_fall_due_with_wall_time() -> None:
    pacer = Pacer(0.001)
    assert pacer.due(10.0, 0) == 0  # anchors at the first call
    assert pacer.due(10.0005, 0) == 0
    assert pacer.due(10.001, 0) == 1
    assert pacer.due(10.0105, 1) == 9
    assert pacer.next_time(10) == pytest.approx(10.011)


def test_a_faster_rate_makes_more_steps_due() -> None:
    pacer = Pacer(0.001, rate=4.0)
    pacer.start(0.0, 0)
    assert pacer.due(0.01, 0) == 40
    assert pacer.next_time(40) == pytest.approx(0.01025)


def test_a_stall_re_anchors_instead_of_bursting() -> None:
    pacer = Pacer(0.001, max_lag=0.05)
    pacer.start(0.0, 0)
    assert pacer.due(0.04, 0) == 40  # behind, but within the lag: catch up
    assert pacer.due(1.0, 40) == 1  # a second late: drop the lag, go on from now
    assert pacer.lag_events == 1
    assert pacer.due(1.001, 41) == 1


def test_steps_ahead_of_time_give_nothing_due() -> None:
    pacer = Pacer(0.001)
    pacer.start(0.0, 0)
    assert pacer.due(0.005, 20) == 0


BAD = [(0.0, 1.0, 0.05), (0.001, 0.0, 0.05), (0.001, float("nan"), 0.05), (0.001, 1.0, 0.0)]


@pytest.mark.parametrize(("timestep", "rate", "lag"), BAD)
def test_bad_settings_are_refused(timestep: float, rate: float, lag: float) -> None:
    with pytest.raises(SimError):
        Pacer(timestep, rate, lag)


def test_meter_gives_the_factor_over_its_window() -> None:
    meter = RateMeter(window=1.0)
    assert meter.factor == 0.0
    for k in range(30):
        meter.add(0.1 * k, 0.25 * k)  # 2.5 simulated seconds per wall second
    assert meter.factor == pytest.approx(2.5)
    meter.add(3.0, 100.0)  # a jump dominates only while it is in the window
    assert meter.factor > 2.5
    meter.reset()
    assert meter.factor == 0.0
