"""The recorder node: every topic of the graph into one MCAP file.

It polls the graph (``discovery_period``) and subscribes to each new topic accepted by
``include``/``exclude`` once it has a publisher, with raw (serialized) subscriptions:
nothing is deserialized. Each subscription asks for what the publishers offer
(reliable if all are, transient local if all are, so latched messages arrive) with a
deep history (``history_depth``). The subscriptions live on a helper node that no
executor waits on; a timer takes everything waiting in them every ``take_period``
seconds and hands it to the writer thread, which compresses and writes chunks
(``chunk_bytes`` / ``chunk_seconds``, ``compression``). So DDS callbacks never wait
for the disk, and a burst costs one wake-up, not one per message.

A reliable publisher's messages can still be lost before they reach the recorder: when
it keeps a shallow history (``depth`` 10 or 100 is usual) and the recorder's process is
held up longer than that history lasts, DDS replaces messages the recorder has not yet
acknowledged (best-effort messages may be dropped at any time). No subscriber can get
those back. The recorder says so instead of leaving silent gaps: it takes DDS's
message-lost status of each subscription every second, warns per topic, and counts
them in the closing line.

Parameters (see ``config/recorder.yaml``): ``output`` (never overwritten: the next
free name ``run_1.mcap``... is taken), ``include``, ``exclude`` (regular expressions
over whole topic names), ``compression`` (zstd, lz4, none), ``chunk_bytes``,
``chunk_seconds``, ``discovery_period``, ``take_period``, ``history_depth``.

On SIGINT or SIGTERM it takes what is waiting, writes it and closes the file with its
summary (exit 0). When the output cannot be created or written (unwritable path, disk
full) it logs one error naming the file, keeps what was written readable, and exits 1;
bad parameters exit 2.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.event_handler import UnsupportedEventTypeError
from rclpy.exceptions import ParameterException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription

from tmkit.bag import (
    BagError,
    BagWriter,
    DefinitionSource,
    TopicFilter,
    TopicSpec,
    WriterOptions,
    prefixes_from_environment,
    subscription_qos,
    unknown_definition,
)
from tmkit_bag.ros_edge import (
    LostMessages,
    from_rclpy_qos,
    message_class,
    one_line,
    take_serialized,
    to_rclpy_qos,
    type_hash_text,
)
from tmkit_bag.stop import StopRequest
from tmkit_bag.writer_thread import Batch, WriterThread

EXIT_OK, EXIT_FAILED, EXIT_BAD_PARAMETERS = 0, 1, 2
#: Queued batches (one per take_period) above which the recorder warns: about 10 s.
BACKLOG_WARNING = 2000
#: Seconds between two checks for lost messages (so at most one warning per topic).
LOST_CHECK_PERIOD_S = 1.0


class Recorder(Node):
    """Discovers topics, subscribes to them and feeds the writer thread."""

    def __init__(self) -> None:
        super().__init__("recorder")
        self.declare_parameter("output", "recording.mcap")
        self.declare_parameter("include", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("exclude", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("compression", "zstd")
        self.declare_parameter("chunk_bytes", 4 * 1024 * 1024)
        self.declare_parameter("chunk_seconds", 1.0)
        self.declare_parameter("discovery_period", 0.25)
        self.declare_parameter("take_period", 0.005)
        self.declare_parameter("history_depth", 1000)
        self.topic_filter = TopicFilter(
            include=tuple(self._strings("include")), exclude=tuple(self._strings("exclude"))
        )
        self.writer_options = WriterOptions(
            compression=str(self.get_parameter("compression").value),
            chunk_bytes=int(self._number("chunk_bytes", 1024)),
            chunk_seconds=self._number("chunk_seconds", 1e-3),
        )
        self.output_path = Path(str(self.get_parameter("output").value)).expanduser()
        self.history_depth = int(self._number("history_depth", 1))
        self.discovery_period_s = self._number("discovery_period", 0.01)
        self.take_period_s = self._number("take_period", 1e-4)
        # Log times are when DDS received each message (system clock); with simulated
        # time, the ROS clock when the message was taken.
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self._definition_source = DefinitionSource(prefixes_from_environment(os.environ))
        self._taps: list[tuple[int, Subscription]] = []
        self.lost: dict[str, int] = {}  # topic: messages DDS reported lost before delivery
        self._lost_events: list[tuple[str, LostMessages]] = []
        self._topic_ids: dict[str, int] = {}
        self._ignored_topics: set[str] = set()
        self._writer_thread: WriterThread | None = None
        self._taps_node = rclpy.create_node(
            f"{self.get_name()}_subscriptions",
            namespace=self.get_namespace(),
            context=self.context,
            start_parameter_services=False,
            enable_rosout=False,
        )

    def _strings(self, name: str) -> list[str]:
        value = self.get_parameter_or(name, Parameter(name, value=[])).value
        return [str(v) for v in value] if value else []

    def _number(self, name: str, minimum: float) -> float:
        value = self.get_parameter(name).value
        if isinstance(value, bool) or not isinstance(value, int | float) or value < minimum:
            raise BagError(f"parameter {name} is {value!r}", expected=f"a number >= {minimum}")
        return float(value)

    def start(self) -> Path:
        """Create the output and start discovering and taking; the path taken."""
        writer = BagWriter.create(self.output_path, self.writer_options)
        self._writer_thread = WriterThread(writer)
        self.create_timer(self.discovery_period_s, self.discover)
        self.create_timer(self.take_period_s, self.take)
        self.create_timer(LOST_CHECK_PERIOD_S, self.check_lost)
        self.discover()
        return writer.path

    @property
    def failure(self) -> BagError | None:
        return self._writer_thread.failure if self._writer_thread else None

    def discover(self) -> None:
        """Subscribe to every new accepted topic that has a publisher."""
        for topic, types in self.get_topic_names_and_types():
            if (
                topic in self._topic_ids
                or topic in self._ignored_topics
                or not self.topic_filter.accepts(topic)
            ):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far: their QoS says nothing of the data
            if len(types) > 1:
                self.get_logger().warning(
                    f"{topic} has several types {types}; recording {types[0]}"
                )
            self._subscribe(topic, types[0], publishers)

    def _subscribe(self, topic: str, type_name: str, publishers: list[Any]) -> None:
        try:
            msg_type = message_class(type_name)
        except LookupError as error:
            self.get_logger().warning(f"not recording {topic}: {one_line(error)}")
            self._ignored_topics.add(topic)
            return
        try:
            definition = self._definition_source.definition(type_name)
        except BagError as error:  # not installed, or a malformed interface file
            self.get_logger().warning(f"{topic}: recording without a schema: {one_line(error)}")
            definition = unknown_definition(type_name)
        offers = tuple(from_rclpy_qos(p.qos_profile) for p in publishers)
        qos = subscription_qos(offers, self.history_depth)
        if len({p.reliability for p in offers}) > 1:
            self.get_logger().warning(
                f"{topic}: not all publishers are reliable; subscribing best effort, so "
                "messages of the reliable ones may be lost"
            )
        if len({p.durability for p in offers}) > 1:
            self.get_logger().warning(
                f"{topic}: not all publishers are transient local; subscribing volatile, so "
                "their earlier latched messages are not received"
            )
        if self._writer_thread is None:
            return
        topic_id = len(self._taps)
        spec = TopicSpec(topic, definition, offers, type_hash_text(publishers[0].topic_type_hash))
        self._writer_thread.add_topic(topic_id, spec)
        subscription = self._taps_node.create_subscription(
            msg_type, topic, lambda _msg: None, to_rclpy_qos(qos), raw=True
        )
        self._taps.append((topic_id, subscription))
        try:
            self._lost_events.append((topic, LostMessages(subscription)))
        except UnsupportedEventTypeError:
            self.get_logger().warning(
                f"{topic}: this RMW does not report lost messages; gaps go unreported",
                once=True,
            )
        self._topic_ids[topic] = topic_id
        latched = " (latched)" if qos.latched else ""
        self.get_logger().info(f"recording {topic} [{type_name}]{latched}")

    def check_lost(self) -> None:
        """Count (and warn of) the messages DDS reported lost since the last check."""
        for topic, event in self._lost_events:
            lost = event.take()
            if lost <= 0:
                continue
            self.lost[topic] = self.lost.get(topic, 0) + lost
            self.get_logger().warning(
                f"{topic}: {self.lost[topic]} messages lost before they reached the "
                "recorder so far: the publisher's history was overwritten before the "
                "recorder received them, or they were sent best effort"
            )

    def take(self) -> None:
        """Hand everything waiting in the subscriptions to the writer thread."""
        if self._writer_thread is None:
            return
        batch: Batch = []
        sim_now = self.get_clock().now().nanoseconds if self.sim_time else 0
        for topic_id, subscription in self._taps:
            for data, info in take_serialized(subscription):
                received = sim_now or info.get("received_timestamp") or time.time_ns()
                sequence = info.get("publication_sequence_number") or 0
                batch.append((topic_id, received, info.get("source_timestamp", 0), sequence, data))
        if batch:
            batch.sort(key=lambda m: m[1])
            self._writer_thread.add_messages(batch)
            backlog = self._writer_thread.backlog()
            if backlog > BACKLOG_WARNING:
                self.get_logger().warning(
                    f"the writer is {backlog} batches behind (the disk is slow or the CPU "
                    "busy); messages wait in memory",
                    throttle_duration_sec=5.0,
                )

    def finish(self) -> str:
        """Take what is left and close the file; what was recorded. Raises the
        :class:`BagError` that stopped writing, if one did."""
        if self._writer_thread is None:
            return "nothing was recorded"
        self.take()
        self.check_lost()
        failure = self._writer_thread.stop()
        if failure is not None:
            raise failure
        writer = self._writer_thread.writer
        closed = (
            f"closed {writer.path}: {writer.counts.messages} messages on "
            f"{len(self._topic_ids)} topics in {writer.counts.chunks} chunks"
        )
        if not self.lost:
            return closed
        per_topic = ", ".join(f"{topic} {n}" for topic, n in sorted(self.lost.items()))
        return f"{closed}; {sum(self.lost.values())} lost before reaching it ({per_topic})"

    def destroy_node(self) -> None:
        for _, event in self._lost_events:
            event.destroy()
        self._taps_node.destroy_node()
        super().destroy_node()


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest().install()
    node: Recorder | None = None
    try:
        try:
            node = Recorder()
        except (BagError, ParameterException) as error:
            rclpy.logging.get_logger("recorder").error(f"bad parameters: {one_line(error)}")
            return EXIT_BAD_PARAMETERS
        return _record(node, stop)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def _record(node: Recorder, stop: StopRequest) -> int:
    logger = node.get_logger()
    try:
        path = node.start()
    except BagError as error:
        logger.error(f"cannot record: {one_line(error)}")
        return EXIT_FAILED
    logger.info(f"recording to {path}")
    status = EXIT_OK
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop.is_set() and node.failure is None:
            executor.spin_once(timeout_sec=0.05)
    except Exception as error:  # keep what was recorded, then report
        logger.error(f"internal error while recording: {error!r}")
        status = EXIT_FAILED
    try:
        logger.info(node.finish())
    except BagError as error:
        logger.error(f"recording stopped: {one_line(error)}")
        status = EXIT_FAILED
    return status


if __name__ == "__main__":
    sys.exit(main())
