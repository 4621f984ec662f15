"""The recorder's writer thread: compression and file IO away from DDS.

The node hands over topics and batches of serialized messages through a queue; this
thread registers the channels, writes the messages, closes chunks that are due, and on
:meth:`WriterThread.stop` drains the queue and writes the summary. A write error (disk
full, file too large, I/O error) stops the writing: the error is kept for the node to
report, and what was written before stays readable up to its last complete chunk.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from tmkit.bag import BagError, BagWriter, TopicSpec

#: A batch of messages: (topic id, log time ns, publish time ns, sequence, data).
Batch = list[tuple[int, int, int, int, bytes]]


@dataclass(frozen=True)
class _Topic:
    topic_id: int
    spec: TopicSpec


_STOP = object()


class WriterThread:
    """Owns a :class:`BagWriter` and writes to it from its own thread."""

    def __init__(self, writer: BagWriter, poll_period_s: float = 0.05) -> None:
        self.writer = writer
        self._queue: queue.SimpleQueue[object] = queue.SimpleQueue()
        self._poll = poll_period_s
        self._channels: dict[int, int] = {}  # topic id -> channel id
        self._failure: BagError | None = None
        self._failed = threading.Event()
        self.dropped = 0  # messages not written after a failure
        self._thread = threading.Thread(target=self._run, name="mcap-writer", daemon=True)
        self._thread.start()

    @property
    def failure(self) -> BagError | None:
        """The error that stopped writing, once there is one."""
        return self._failure if self._failed.is_set() else None

    def add_topic(self, topic_id: int, spec: TopicSpec) -> None:
        self._queue.put(_Topic(topic_id, spec))

    def add_messages(self, batch: Batch) -> None:
        self._queue.put(batch)

    def backlog(self) -> int:
        """Items (topics or batches) waiting to be written."""
        return self._queue.qsize()

    def stop(self, timeout_s: float | None = None) -> BagError | None:
        """Write what is queued, close the file (with its summary unless writing
        failed), and end the thread; the failure, if any."""
        self._queue.put(_STOP)
        self._thread.join(timeout_s)
        return self.failure

    def _run(self) -> None:
        writer = self.writer
        try:
            while True:
                try:
                    item = self._queue.get(timeout=self._poll)
                except queue.Empty:
                    self._attempt(lambda: writer.close_chunk_if_due(time.monotonic_ns()))
                    continue
                if item is _STOP:
                    break
                if isinstance(item, _Topic):
                    self._attempt(lambda topic=item: self._register(topic))
                elif isinstance(item, list):
                    self._write_batch(item)
        finally:
            self._attempt(writer.close, even_after_failure=True)

    def _register(self, topic: _Topic) -> None:
        self._channels[topic.topic_id] = self.writer.add_topic(topic.spec)

    def _write_batch(self, batch: Batch) -> None:
        if self._failed.is_set():
            self.dropped += len(batch)
            return
        writer = self.writer
        channels = self._channels
        now = time.monotonic_ns()
        try:
            for topic_id, log_ns, publish_ns, sequence, data in batch:
                writer.write(channels[topic_id], log_ns, publish_ns, data, now, sequence)
            writer.close_chunk_if_due(now)
        except BagError as error:
            self._fail(error)
            self.dropped += len(batch)

    def _attempt(self, action: Callable[[], object], even_after_failure: bool = False) -> None:
        if self._failed.is_set() and not even_after_failure:
            return
        try:
            action()
        except BagError as error:
            self._fail(error)

    def _fail(self, error: BagError) -> None:
        if not self._failed.is_set():
            self._failure = error
            self._failed.set()
