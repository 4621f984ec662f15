"""Absolute deadlines of a periodic loop, as ros2_control's loop keeps them: the next
wake-up is the previous deadline plus one period (not "now plus a period", which
would let every delay push all later cycles back). A cycle that wakes more than a
whole period late skips the deadlines it missed instead of running a burst of
catch-up cycles. Pure arithmetic on times given by the caller (s, one monotonic
clock); the loop thread owns the clock and the sleeping.
"""

from __future__ import annotations

import math

from tmkit.control.errors import ControlError


class DeadlineSchedule:
    """Deadlines ``start + i·period`` for a loop started at ``start``."""

    def __init__(self, period: float, start: float) -> None:
        if not (period > 0.0 and math.isfinite(period)):
            raise ControlError(f"a loop period must be positive and finite, got {period}")
        self.period = period
        self.deadline = start + period
        self.missed = 0  # deadlines skipped since the start

    def advance(self, now: float) -> float:
        """The deadline after the cycle that woke at ``now``: one period after the
        current one, or, when ``now`` is past that already, the first deadline of the
        same grid after ``now`` (counting the skipped ones in :attr:`missed`)."""
        following = self.deadline + self.period
        if now >= following:
            skipped = math.floor((now - self.deadline) / self.period)
            following = self.deadline + (skipped + 1) * self.period
            if following <= now:  # rounding at an exact multiple
                following += self.period
                skipped += 1
            self.missed += skipped
        self.deadline = following
        return following

    def sleep_time(self, now: float, busy_wait: float) -> float:
        """How long to sleep before busy-waiting the last ``busy_wait`` s (≥ 0)."""
        return max(0.0, self.deadline - now - busy_wait)
