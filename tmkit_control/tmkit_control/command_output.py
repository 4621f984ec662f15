"""Handing the loop's command to a publisher thread through a preallocated double buffer.

The loop writes each command into the back buffer (no lock: only the loop touches
it), then swaps the buffers and wakes the publisher under a lock held for a few
assignments; the publisher copies the front buffer out under the same lock and
publishes outside it. Publishing (message conversion, DDS) allocates, so it never
runs on the loop. A publisher that falls behind publishes the newest command and
skips the ones in between (counted in :attr:`CommandOutput.skipped`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: publish(positions, velocities, sequence): called on the publisher thread.
PublishFn = Callable[[FloatArray, FloatArray, int], None]


class CommandOutput:
    """A double buffer of (positions, velocities) of ``n`` joints and its publisher
    thread calling ``publish`` with copies it owns."""

    def __init__(self, n: int, publish: PublishFn, name: str = "command-publisher") -> None:
        self._buffers = [(np.zeros(n), np.zeros(n)), (np.zeros(n), np.zeros(n))]
        self._front = 0
        self._sequence = 0  # commands written
        self._published = 0  # sequence of the last one published
        self._out = (np.zeros(n), np.zeros(n))
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._running = True
        self._publish = publish
        self.skipped = 0
        self.errors = 0
        self.last_error: str | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def write(self, positions: FloatArray, velocities: FloatArray) -> None:
        """Hand over one command (the loop calls this; it allocates nothing)."""
        back = 1 - self._front
        p, v = self._buffers[back]
        np.copyto(p, positions)
        np.copyto(v, velocities)
        with self._lock:
            self._front = back
            self._sequence += 1
        self._wake.set()

    def close(self, timeout: float = 1.0) -> None:
        self._running = False
        self._wake.set()
        self._thread.join(timeout)

    @property
    def sequence(self) -> int:
        return self._sequence

    def _run(self) -> None:
        p_out, v_out = self._out
        while self._running:
            self._wake.wait(0.1)
            self._wake.clear()
            with self._lock:
                sequence = self._sequence
                if sequence == self._published:
                    continue
                p, v = self._buffers[self._front]
                np.copyto(p_out, p)
                np.copyto(v_out, v)
            self.skipped += max(0, sequence - self._published - 1)
            self._published = sequence
            try:
                self._publish(p_out, v_out, sequence)
            except Exception as error:  # a failed publish must not end the thread
                self.errors += 1
                self.last_error = repr(error)
