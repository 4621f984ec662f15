"""The timing of replay: which recorded time is played when.

A pass over a recording starts at recorded time ``recorded_start_ns`` (the first
message plus the start offset) at the monotonic wall time ``wall_start_ns``; recorded
durations are divided by ``rate`` (2.0 plays twice as fast). The player publishes each
message at :meth:`Timeline.wall_time` of its log time and ``/clock`` with
:meth:`Timeline.recorded_time` of the wall time. All times are integer ns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tmkit.bag.errors import BagError

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class PlaybackOptions:
    """``rate`` (> 0; 1.0 is real time), ``start_offset_s`` (s into the recording, >= 0),
    ``loop`` (play again from the offset after the end)."""

    rate: float = 1.0
    start_offset_s: float = 0.0
    loop: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise BagError(f"parameter rate is {self.rate}", expected="a finite number above 0")
        if not (math.isfinite(self.start_offset_s) and self.start_offset_s >= 0.0):
            raise BagError(
                f"parameter start_offset is {self.start_offset_s}",
                expected="a finite number of seconds, at least 0",
            )

    def first_played_ns(self, recording_start_ns: int) -> int:
        """The recorded time a pass starts at."""
        return recording_start_ns + round(self.start_offset_s * NS_PER_S)


@dataclass(frozen=True)
class Timeline:
    """One pass: recorded time ``recorded_start_ns`` is played at wall time
    ``wall_start_ns``, and time runs ``rate`` times as fast as recorded."""

    recorded_start_ns: int
    wall_start_ns: int
    rate: float

    def wall_time(self, recorded_ns: int) -> int:
        """When to play recorded time ``recorded_ns`` (monotonic ns)."""
        return self.wall_start_ns + round((recorded_ns - self.recorded_start_ns) / self.rate)

    def recorded_time(self, wall_ns: int) -> int:
        """The recorded time being played at wall time ``wall_ns`` (what /clock says);
        never before the start of the pass."""
        elapsed = max(0, wall_ns - self.wall_start_ns)
        return self.recorded_start_ns + round(elapsed * self.rate)
