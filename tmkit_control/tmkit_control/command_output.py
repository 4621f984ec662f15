"""Publishing the loop's commands: a thread of the node that waits for each command the
loop's process writes (under a seqlock in shared memory), copies it out and publishes
it. Publishing (serialization, DDS) allocates, so it never runs in the loop. A
publisher that falls behind publishes the newest command and skips the ones in
between (counted in :attr:`CommandPublisher.skipped`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: publish(positions, velocities, sequence): called on the publisher thread.
PublishFn = Callable[[FloatArray, FloatArray, int], None]
#: wait(timeout) -> whether a new command may be there.
WaitFn = Callable[[float], bool]
#: read(positions, velocities) -> the command's sequence number (-1: torn).
ReadFn = Callable[[FloatArray, FloatArray], int]


class CommandPublisher:
    """The thread that publishes the commands of ``n`` joints."""

    def __init__(
        self, n: int, wait: WaitFn, read: ReadFn, publish: PublishFn, name: str = "commands"
    ) -> None:
        self._positions, self._velocities = np.zeros(n), np.zeros(n)
        self._wait, self._read, self._publish = wait, read, publish
        self._running = True
        self._last = 0
        self.published = 0
        self.skipped = 0
        self.errors = 0
        self.last_error: str | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def close(self, timeout: float = 1.0) -> None:
        self._running = False
        self._thread.join(timeout)

    def _run(self) -> None:
        p, v = self._positions, self._velocities
        while self._running:
            if not self._wait(0.1):
                continue
            sequence = self._read(p, v)
            if sequence <= self._last:  # torn (-1), or already published
                continue
            # The writer moves the sequence by 2 per command.
            self.skipped += max(0, (sequence - self._last) // 2 - 1)
            self._last = sequence
            try:
                self._publish(p, v, sequence)
                self.published += 1
            except Exception as error:  # a failed publish must not end the thread
                self.errors += 1
                self.last_error = repr(error)
