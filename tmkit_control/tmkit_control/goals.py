"""The one goal the controller runs at a time, across its two action servers.

A new FollowJointTrajectory goal preempts a running trajectory (as ros2_control
does); a running plan (Execute) is never preempted: goals of either kind are
rejected until it ends or is canceled.
"""

from __future__ import annotations

import itertools
import threading


class GoalSlot:
    """Who holds the controller: a token per claim, and whether it was preempted."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._active: tuple[str, int] | None = None
        self._preempted: set[int] = set()
        self._tokens = itertools.count(1)

    def busy_with_plan(self) -> bool:
        with self._lock:
            return self._active is not None and self._active[0] == "execute"

    def claim(self, kind: str) -> int | None:
        """A token for a goal of ``kind``, preempting a running trajectory; ``None``
        while a plan runs."""
        with self._lock:
            if self._active is not None:
                if self._active[0] == "execute":
                    return None
                self._preempted.add(self._active[1])
            token = next(self._tokens)
            self._active = (kind, token)
            return token

    def preempted(self, token: int) -> bool:
        with self._lock:
            return token in self._preempted

    def release(self, token: int) -> None:
        with self._lock:
            self._preempted.discard(token)
            if self._active is not None and self._active[1] == token:
                self._active = None
