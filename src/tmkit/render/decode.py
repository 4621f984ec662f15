"""Recorded messages as values, without ROS: CDR bytes decoded by the recording's own
schemas.

Each channel of an MCAP recording carries the ``ros2msg`` schema of its type; mcap_ros2's
decoder (pure Python, no rclpy) builds a decoder from that text. So a recording decodes
as it was written, on a machine without the workspace built or sourced, and whatever
version of the interfaces made it. A decoded message has the fields of its type as
attributes (arrays as lists).

The decoder's parser accepts only type names of letters and digits, while rosidl names
the types it generates for actions and services with underscores
(``Execute_FeedbackMessage``, ``Execute_Feedback``). :func:`decodable_schema` renames such
types, wherever the schema declares or uses them, to their names without underscores; the
bytes do not depend on type names.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from tmkit.bag.recording import BagMessage, ChannelInfo, Recording
from tmkit.render.errors import RenderError

Decoder = Callable[[bytes], Any]
_SECTION = re.compile(r"^MSG:\s+(\S+)\s*$", re.MULTILINE)


def decodable_schema(name: str, text: str) -> tuple[str, str]:
    """``name`` and ``text`` of a ros2msg schema with every type it declares whose name
    holds an underscore renamed (see the module docstring)."""
    renames = {}
    for declared in (name, *_SECTION.findall(text)):
        short = declared.split("/")[-1]
        if "_" in short:
            renames[short] = short.replace("_", "")
    if not renames:
        return name, text
    words = "|".join(re.escape(w) for w in sorted(renames, key=len, reverse=True))
    pattern = re.compile(rf"(?<![A-Za-z0-9_])({words})(?![A-Za-z0-9_])")

    def rename(value: str) -> str:
        return pattern.sub(lambda m: renames[m.group(1)], value)

    return rename(name), rename(text)


class MessageDecoder:
    """Decodes the messages of one recording, building each channel's decoder once."""

    def __init__(self, recording: Recording) -> None:
        self._recording = recording
        self._decoders: dict[int, Decoder] = {}

    def decoder(self, channel: ChannelInfo) -> Decoder:
        """The decoder of ``channel`` (``RenderError`` when its schema cannot be used)."""
        decoder = self._decoders.get(channel.id)
        if decoder is not None:
            return decoder
        from mcap.exceptions import McapError
        from mcap.records import Schema
        from mcap_ros2.decoder import DecoderFactory

        name, text = decodable_schema(channel.type_name, channel.schema_text)
        schema = Schema(
            id=channel.id, name=name, encoding=channel.schema_encoding, data=text.encode("utf-8")
        )
        try:
            made = DecoderFactory().decoder_for(channel.message_encoding, schema)
        except (McapError, ValueError, KeyError, IndexError, TypeError) as error:
            raise RenderError(
                f"{self._recording.path}: cannot read the schema of {channel.topic} "
                f"({channel.type_name}): {error}",
                expected="a ros2msg schema, as rosbag2 and the tmkit recorder write",
            ) from None
        if made is None:
            raise RenderError(
                f"{self._recording.path}: {channel.topic} is recorded as "
                f"{channel.message_encoding or '?'} with a {channel.schema_encoding or 'missing'}"
                " schema",
                expected="cdr messages with a ros2msg schema",
            )
        self._decoders[channel.id] = made
        return made

    def decode(self, message: BagMessage) -> Any:
        """The message's fields (``RenderError`` naming the topic for damaged bytes)."""
        decoder = self.decoder(message.channel)
        try:
            return decoder(message.data)
        except Exception as error:  # the CDR reader raises many kinds for short data
            raise RenderError(
                f"{self._recording.path}: a {message.channel.topic} message at log time "
                f"{message.log_time_ns} ns cannot be decoded: {error}",
                expected=f"CDR bytes of {message.channel.type_name}",
            ) from None
