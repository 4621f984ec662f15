"""The player node: an MCAP recording published back onto DDS with its original timing.

Each recorded topic (accepted by ``include``/``exclude``) gets a publisher of its type
with the QoS its recorded publishers offered (``offered_qos_profiles``: latched topics
are published latched, as deep as all their recorded publishers together). Messages
are published as the serialized bytes they were recorded as, at their log times
relative to the first played one, divided by ``rate``; ``start_offset`` (s) skips the
beginning (the last messages of latched topics before it are published at the start,
so late subscribers see the state of that moment); ``loop`` plays again and again.
With ``publish_clock`` it publishes ``/clock`` (``rosgraph_msgs/Clock``) at
``clock_rate`` Hz following the recorded time (a recorded ``/clock`` topic is then
not replayed). ``wait_for_subscribers`` holds the start until every topic has a
subscriber (at most ``wait_timeout`` s); ``start_delay`` waits a further while.

A truncated file is played as far as it can be recovered, with a warning saying where
it is cut. A missing or non-MCAP input logs one error and exits 1; bad parameters exit
2. It exits 0 when done (never, when looping) or on SIGINT/SIGTERM.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from tmkit.bag import (
    BagError,
    BagMessage,
    ChannelInfo,
    PlaybackOptions,
    Recording,
    Reliability,
    Timeline,
    TopicFilter,
    iter_messages,
    open_recording,
    playback_qos,
)
from tmkit_bag.ros_edge import message_class, one_line, to_rclpy_qos
from tmkit_bag.stop import StopRequest

EXIT_OK, EXIT_FAILED, EXIT_BAD_PARAMETERS = 0, 1, 2
CLOCK_TOPIC = "/clock"
_NS = 1_000_000_000


@dataclass(frozen=True)
class _Output:
    """A played topic: its publisher, whether it is latched, and its playback depth."""

    publisher: Any
    latched: bool
    reliable: bool
    depth: int


class Player(Node):
    """Publishes a recording; :meth:`play` runs in the caller's thread."""

    def __init__(self) -> None:
        super().__init__("player")
        self.declare_parameter("input", "")
        self.declare_parameter("rate", 1.0)
        self.declare_parameter("start_offset", 0.0)
        self.declare_parameter("loop", False)
        self.declare_parameter("publish_clock", True)
        self.declare_parameter("clock_rate", 100.0)
        self.declare_parameter("include", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("exclude", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("wait_for_subscribers", False)
        self.declare_parameter("wait_timeout", 10.0)
        self.declare_parameter("start_delay", 0.0)
        self.declare_parameter("min_depth", 100)
        input_path = str(self.get_parameter("input").value)
        if not input_path:
            raise BagError("parameter input is empty", expected="the path of an MCAP file")
        self.input_path = input_path
        self.playback = PlaybackOptions(
            rate=self._number("rate", 0.0),
            start_offset_s=self._number("start_offset", 0.0),
            loop=bool(self.get_parameter("loop").value),
        )
        self.publish_clock = bool(self.get_parameter("publish_clock").value)
        self.clock_period_ns = round(_NS / self._number("clock_rate", 0.01))
        self.topic_filter = TopicFilter(
            include=tuple(self._strings("include")), exclude=tuple(self._strings("exclude"))
        )
        self.wait_for_subscribers = bool(self.get_parameter("wait_for_subscribers").value)
        self.wait_timeout_s = self._number("wait_timeout", 0.0)
        self.start_delay_s = self._number("start_delay", 0.0)
        self.min_depth = int(self._number("min_depth", 1))
        self._outputs: dict[int, _Output] = {}
        self._clock_publisher: Any = None
        self.published = 0

    def _strings(self, name: str) -> list[str]:
        value = self.get_parameter_or(name, Parameter(name, value=[])).value
        return [str(v) for v in value] if value else []

    def _number(self, name: str, minimum: float) -> float:
        value = self.get_parameter(name).value
        if isinstance(value, bool) or not isinstance(value, int | float) or value < minimum:
            raise BagError(f"parameter {name} is {value!r}", expected=f"a number >= {minimum}")
        return float(value)

    def open(self) -> Recording:
        """Read the recording and create a publisher for each topic that is played."""
        recording = open_recording(self.input_path)
        log = self.get_logger()
        if recording.truncation is not None:
            log.warning(
                f"{recording.path} is truncated: {recording.truncation.describe()}; "
                f"playing the {recording.message_count} messages that can be recovered"
            )
        for channel in recording.channels.values():
            self._add_output(recording, channel)
        if self.publish_clock:
            clock_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            self._clock_publisher = self.create_publisher(Clock, CLOCK_TOPIC, clock_qos)
        return recording

    def _add_output(self, recording: Recording, channel: ChannelInfo) -> None:
        log = self.get_logger()
        topic = channel.topic
        if not self.topic_filter.accepts(topic):
            return
        if topic == CLOCK_TOPIC and self.publish_clock:
            log.info(f"not replaying the recorded {CLOCK_TOPIC}: publish_clock is on")
            return
        if channel.message_encoding != "cdr":
            log.warning(f"not playing {topic}: message encoding '{channel.message_encoding}'")
            return
        try:
            msg_type = message_class(channel.type_name)
        except (LookupError, BagError) as error:
            log.warning(f"not playing {topic}: {one_line(error)}")
            return
        try:
            offers = channel.offered_qos(recording.path)
        except BagError as error:
            log.warning(f"{topic}: {one_line(error)}; publishing reliable and volatile")
            offers = ()
        qos = playback_qos(offers, self.min_depth)
        publisher = self.create_publisher(msg_type, topic, to_rclpy_qos(qos))
        self._outputs[channel.id] = _Output(
            publisher, qos.latched, qos.reliability == Reliability.RELIABLE, qos.depth
        )
        latched = " (latched)" if qos.latched else ""
        log.info(f"playing {topic} [{channel.type_name}]{latched}")

    def wait_for_subscriptions(self, stop: StopRequest) -> None:
        """Wait until every played topic has a subscriber (bounded by ``wait_timeout``)."""
        deadline = time.monotonic() + self.wait_timeout_s
        while not stop.is_set():
            missing = [
                o for o in self._outputs.values() if o.publisher.get_subscription_count() == 0
            ]
            if not missing:
                return
            if time.monotonic() > deadline:
                names = ", ".join(sorted(o.publisher.topic_name for o in missing))
                self.get_logger().warning(f"starting without subscribers on {names}")
                return
            stop.sleep(0.01)

    def play(self, recording: Recording, stop: StopRequest) -> None:
        """Publish the recording (again and again when looping) until done or stopped."""
        if self.start_delay_s > 0.0:
            stop.sleep(self.start_delay_s)
        first = self.playback.first_played_ns(recording.start_ns)
        while not stop.is_set():
            timeline = Timeline(first, time.monotonic_ns(), self.playback.rate)
            if self._play_pass(recording, timeline, stop) == 0:
                self.get_logger().warning(
                    "nothing to play: no message of a played topic at or after start_offset"
                )
                break
            if not self.playback.loop:
                break
        self._wait_for_acknowledgements()

    def _messages(self, recording: Recording, first_ns: int) -> Iterator[tuple[bool, BagMessage]]:
        """(due now, message): the latched topics' last messages before the start
        offset first (at most each topic's depth), then the messages from it on."""
        outputs = self._outputs
        held: dict[int, list[BagMessage]] = {}
        stream = iter_messages(recording, lambda c: c.id in outputs)
        for message in stream:
            if message.log_time_ns >= first_ns:
                for channel_id, kept in held.items():
                    for early in kept[-outputs[channel_id].depth :]:
                        yield True, early
                held = {}
                yield False, message
                break
            if outputs[message.channel.id].latched:
                held.setdefault(message.channel.id, []).append(message)
        for channel_id, kept in held.items():
            for early in kept[-outputs[channel_id].depth :]:
                yield True, early
        for message in stream:
            yield False, message

    def _play_pass(self, recording: Recording, timeline: Timeline, stop: StopRequest) -> int:
        """One pass over the recording; how many messages from the start offset on it
        published (the latched state before the offset does not count)."""
        published = 0
        next_clock = timeline.wall_start_ns
        for due_now, message in self._messages(recording, timeline.recorded_start_ns):
            due = timeline.wall_start_ns if due_now else timeline.wall_time(message.log_time_ns)
            while True:
                now = time.monotonic_ns()
                if self._clock_publisher is not None and next_clock <= min(now, due):
                    self._publish_clock(timeline.recorded_time(now))
                    # After a stall, tick on from now rather than catch up in a burst.
                    next_clock = max(next_clock, now) + self.clock_period_ns
                    continue
                if now >= due:
                    break
                wake = min(due, next_clock) if self._clock_publisher is not None else due
                if stop.sleep((wake - now) / _NS):
                    return published
            self._outputs[message.channel.id].publisher.publish(message.data)
            self.published += 1
            published += 0 if due_now else 1
        if self._clock_publisher is not None:
            self._publish_clock(timeline.recorded_time(time.monotonic_ns()))
        return published

    def _publish_clock(self, recorded_ns: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(recorded_ns, _NS)
        self._clock_publisher.publish(msg)

    def _wait_for_acknowledgements(self) -> None:
        """Give reliable subscribers the last messages before the publishers go."""
        deadline = time.monotonic() + 5.0
        for output in self._outputs.values():
            if output.reliable:
                left = max(0.0, deadline - time.monotonic())
                output.publisher.wait_for_all_acked(Duration(seconds=left))


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopRequest().install()
    node: Player | None = None
    try:
        try:
            node = Player()
        except (BagError, ParameterException) as error:
            rclpy.logging.get_logger("player").error(f"bad parameters: {one_line(error)}")
            return EXIT_BAD_PARAMETERS
        return _run(node, stop)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def _run(node: Player, stop: StopRequest) -> int:
    logger = node.get_logger()
    try:
        recording = node.open()
    except BagError as error:
        logger.error(f"cannot play: {one_line(error)}")
        return EXIT_FAILED
    # The node's services (parameters) answer while the main thread plays.
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    services_done = StopRequest()

    def serve() -> None:
        while not services_done.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=serve, name="player-services", daemon=True)
    spinner.start()
    try:
        if node.wait_for_subscribers:
            node.wait_for_subscriptions(stop)
        logger.info(f"playing {recording.path} at rate {node.playback.rate}")
        node.play(recording, stop)
        logger.info(f"published {node.published} messages")
        return EXIT_OK
    except BagError as error:
        logger.error(f"playback stopped: {one_line(error)}")
        return EXIT_FAILED
    finally:
        services_done.set()
        spinner.join(timeout=2.0)
        executor.remove_node(node)


if __name__ == "__main__":
    sys.exit(main())
