"""Stopping a node on SIGINT or SIGTERM.

The signal handler only sets a flag: taking a lock in a signal handler (as
``threading.Event.set`` does) can deadlock when the signal arrives while the main
thread holds that lock. The main thread polls the flag, and sleeps in short slices.
"""

from __future__ import annotations

import signal
import time
from types import FrameType

#: The longest single sleep, s: how late a stop request may be noticed.
SLICE_S = 0.01


class StopRequest:
    """Set when SIGINT or SIGTERM arrives (after :meth:`install`)."""

    def __init__(self) -> None:
        self._requested = False
        self.signal_name: str | None = None

    def install(self) -> StopRequest:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        self._requested = True
        self.signal_name = signal.Signals(signum).name

    def is_set(self) -> bool:
        return self._requested

    def set(self) -> None:
        self._requested = True

    def sleep(self, seconds: float) -> bool:
        """Sleep up to ``seconds`` (monotonic); whether a stop was requested."""
        deadline = time.monotonic() + seconds
        while not self._requested:
            left = deadline - time.monotonic()
            if left <= 0.0:
                return False
            time.sleep(min(left, SLICE_S))
        return True
