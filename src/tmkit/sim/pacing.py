"""Pacing simulated time to the wall clock, and measuring how fast it runs.

Pure logic over times the caller passes in (s, from a monotonic clock), so it can be
tested without waiting. A :class:`Pacer` says how many physics steps are due: in paced
mode simulated time follows wall time × ``rate`` (1 = real time) from an anchor; when the
simulation falls more than ``max_lag`` s behind (the machine was busy) it re-anchors
instead of racing to catch up, so the real-time factor drops (and is reported) rather
than the controller seeing a burst of steps. A :class:`RateMeter` gives the real-time
factor over a sliding window.
"""

from __future__ import annotations

import collections
import math

from tmkit.sim.errors import SimError


class Pacer:
    """Steps due at wall time ``now`` for simulated time to follow the wall clock."""

    def __init__(self, timestep: float, rate: float = 1.0, max_lag: float = 0.05) -> None:
        if not (timestep > 0 and math.isfinite(timestep)):
            raise SimError(f"timestep is {timestep}", expected="a timestep > 0 s")
        if not (rate > 0 and math.isfinite(rate)):
            raise SimError(f"real-time rate is {rate}", expected="a rate > 0 (1 = real time)")
        if not max_lag > 0:
            raise SimError(f"max_lag is {max_lag}", expected="max_lag > 0 s")
        self.timestep = timestep
        self.rate = rate
        self.max_lag = max_lag
        self._anchor_wall = 0.0
        self._anchor_steps = 0
        self.lag_events = 0
        self.started = False

    def start(self, now: float, steps: int) -> None:
        """Anchor: ``steps`` taken at wall time ``now``."""
        self._anchor_wall = now
        self._anchor_steps = steps
        self.started = True

    def due(self, now: float, steps: int) -> int:
        """How many steps to take now, ``steps`` having been taken (≥ 0). Falling more
        than ``max_lag`` behind re-anchors (counted in ``lag_events``) and gives 1."""
        if not self.started:
            self.start(now, steps)
        target = self._anchor_steps + math.floor(
            (now - self._anchor_wall) * self.rate / self.timestep + 1e-9
        )
        behind = target - steps
        if behind * self.timestep > self.max_lag * self.rate:
            self.lag_events += 1
            self.start(now, steps + 1)
            return 1
        return max(0, behind)

    def next_time(self, steps: int) -> float:
        """Wall time at which step ``steps + 1`` falls due."""
        return self._anchor_wall + (steps + 1 - self._anchor_steps) * self.timestep / self.rate


class RateMeter:
    """Simulated seconds per wall second over the last ``window`` s of samples."""

    def __init__(self, window: float = 1.0) -> None:
        self.window = window
        self._samples: collections.deque[tuple[float, float]] = collections.deque()

    def add(self, wall: float, sim: float) -> None:
        self._samples.append((wall, sim))
        while len(self._samples) > 2 and wall - self._samples[1][0] >= self.window:
            self._samples.popleft()

    def reset(self) -> None:
        self._samples.clear()

    @property
    def factor(self) -> float:
        """The real-time factor (0 until two samples a moment apart are known)."""
        if len(self._samples) < 2:
            return 0.0
        (w0, s0), (w1, s1) = self._samples[0], self._samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0
