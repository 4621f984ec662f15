"""The latest joint state, from the /joint_states callback to the control loop.

The subscription callback writes the controller's joints (mapped by name, once per
change of the message's name list) into a preallocated buffer under a tiny lock,
with the arrival time on the monotonic clock and the message's stamp; the loop copies
it out under the same lock. Joints missing from a message keep their last value; the
state counts as complete once every controlled joint has been seen. Without
velocities in the messages they are estimated from consecutive positions.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class JointStateInput:
    """Latest positions and velocities of ``names`` (the controller's joint order)."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = tuple(names)
        self._index = {name: i for i, name in enumerate(self.names)}
        n = len(self.names)
        self._q = np.zeros(n)
        self._v = np.zeros(n)
        self._seen = np.zeros(n, dtype=bool)
        self._lock = threading.Lock()
        self._message_names: list[str] = []
        self._source = np.zeros(0, dtype=np.intp)  # message index of each mapped joint
        self._target = np.zeros(0, dtype=np.intp)  # joint index it fills
        self.arrival = -1.0  # monotonic time of the latest message, s (-1: none yet)
        self.longest_gap = 0.0  # longest time between two messages since the last take_gap()
        self.stamp = 0.0  # its header stamp, s
        self.count = 0
        self.complete = False
        self._previous_q = np.zeros(n)
        self._previous_stamp = 0.0

    def on_message(
        self,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        stamp: float,
    ) -> None:
        """The subscription callback's body (off the loop)."""
        arrival = time.monotonic()
        if list(names) != self._message_names:
            self._remap(names)
        if len(position) != len(self._message_names):
            return  # a malformed message: ignored (it cannot be mapped)
        values = np.asarray(position, dtype=np.float64)[self._source]
        has_velocity = len(velocity) == len(position)
        if has_velocity:
            speeds = np.asarray(velocity, dtype=np.float64)[self._source]
        with self._lock:
            if not has_velocity:
                dt = stamp - self._previous_stamp
                previous = self._previous_q[self._target]
                speeds = (values - previous) / dt if dt > 0.0 else self._v[self._target]
            self._q[self._target] = values
            self._v[self._target] = speeds
            self._previous_q[self._target] = values
            self._previous_stamp = stamp
            self._seen[self._target] = True
            if self.arrival >= 0.0:
                self.longest_gap = max(self.longest_gap, arrival - self.arrival)
            self.arrival, self.stamp = arrival, stamp
            self.count += 1
            if not self.complete:
                self.complete = bool(np.all(self._seen))

    def _remap(self, names: Sequence[str]) -> None:
        source, target = [], []
        for i, name in enumerate(names):
            j = self._index.get(name)
            if j is not None:
                source.append(i)
                target.append(j)
        self._message_names = list(names)
        self._source = np.array(source, dtype=np.intp)
        self._target = np.array(target, dtype=np.intp)

    def take_gap(self) -> float:
        """The longest gap between messages since the last call (and start anew), s."""
        with self._lock:
            gap, self.longest_gap = self.longest_gap, 0.0
            return gap

    def missing(self) -> list[str]:
        """Controlled joints never seen in a message."""
        with self._lock:
            return [n for n, seen in zip(self.names, self._seen, strict=True) if not seen]

    def read(self, q: FloatArray, v: FloatArray | None = None) -> float:
        """Copy the latest state into ``q`` (and ``v``); its arrival time (-1: none).
        Allocates nothing (the loop calls it)."""
        with self._lock:
            np.copyto(q, self._q)
            if v is not None:
                np.copyto(v, self._v)
            return self.arrival
