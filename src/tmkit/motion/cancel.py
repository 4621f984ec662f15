"""Cancelling a planning request, and the time budget of one.

A :class:`CancelToken` is made by the caller (a node's action server, the task-motion
loop) and passed to a planning call; another thread calls :meth:`CancelToken.cancel`.
Running OMPL planners stop through their termination condition: the token calls
``terminate()`` on every condition registered with it (a C++ flag, checked by the
planner's every iteration: no Python runs in OMPL's threads for it), and the Python
parts (IK restarts, our planners, Cartesian steps) poll :meth:`Budget.check`. A cancel
stops a request within a few ms.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from tmkit.motion.errors import MotionCancelledError


class CancelToken:
    """A thread-safe, one-way flag: once cancelled, stays cancelled."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._cancelled = False
        self._hooks: dict[int, Callable[[], None]] = {}
        self._next = 0

    @property
    def cancelled(self) -> bool:
        return self._cancelled

    def cancel(self) -> None:
        """Cancel: every registered hook runs once (in this thread), now."""
        with self._lock:
            if self._cancelled:
                return
            self._cancelled = True
            hooks = list(self._hooks.values())
        for hook in hooks:
            hook()

    @contextmanager
    def on_cancel(self, hook: Callable[[], None]) -> Iterator[None]:
        """Run ``hook`` if the token is cancelled while the block runs (at once if it
        already is)."""
        with self._lock:
            key = self._next
            self._next += 1
            already = self._cancelled
            if not already:
                self._hooks[key] = hook
        if already:
            hook()
        try:
            yield
        finally:
            with self._lock:
                self._hooks.pop(key, None)


class Budget:
    """The time left for a request (monotonic clock) and its cancel token."""

    def __init__(self, timeout: float, cancel: CancelToken | None = None) -> None:
        self.start = time.monotonic()
        self.deadline = self.start + timeout
        self.token = cancel if cancel is not None else CancelToken()

    def remaining(self) -> float:
        """Seconds left (0 when past the deadline)."""
        return max(0.0, self.deadline - time.monotonic())

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def expired(self) -> bool:
        return self.token.cancelled or time.monotonic() >= self.deadline

    def check(self) -> None:
        """Raise :class:`MotionCancelledError` if the request was cancelled."""
        if self.token.cancelled:
            raise MotionCancelledError("motion planning was cancelled")
