"""Recording and replay in MCAP, without ROS: message definitions (``ros2msg`` schemas),
QoS metadata, the chunked writer, reading and recovery of truncated files, summaries
and the timing of replay. The recorder and player nodes (package ``tmkit_bag``) call
these; the files are the ones rosbag2 and Foxglove read."""

from tmkit.bag.definitions import (
    DefinitionSource,
    InterfaceType,
    MessageDefinition,
    parse_type_name,
    prefixes_from_environment,
    unknown_definition,
)
from tmkit.bag.errors import BagError, DefinitionNotFoundError, NotMcapError
from tmkit.bag.output import create_exclusive
from tmkit.bag.playback import PlaybackOptions, Timeline
from tmkit.bag.qos import (
    INFINITE,
    Durability,
    History,
    Liveliness,
    QosProfile,
    Reliability,
    decode_offered_qos,
    encode_offered_qos,
    playback_qos,
    subscription_qos,
)
from tmkit.bag.reader import iter_messages, open_recording
from tmkit.bag.recording import BagMessage, ChannelInfo, ChunkInfo, Recording, Truncation
from tmkit.bag.summary import BagSummary, TopicSummary, format_summary, summarize
from tmkit.bag.topics import TopicFilter
from tmkit.bag.writer import BagWriter, TopicSpec, WriterOptions

__all__ = [
    "INFINITE",
    "BagError",
    "BagMessage",
    "BagSummary",
    "BagWriter",
    "ChannelInfo",
    "ChunkInfo",
    "DefinitionNotFoundError",
    "DefinitionSource",
    "Durability",
    "History",
    "InterfaceType",
    "Liveliness",
    "MessageDefinition",
    "NotMcapError",
    "PlaybackOptions",
    "QosProfile",
    "Recording",
    "Reliability",
    "Timeline",
    "TopicFilter",
    "TopicSpec",
    "TopicSummary",
    "Truncation",
    "WriterOptions",
    "create_exclusive",
    "decode_offered_qos",
    "encode_offered_qos",
    "format_summary",
    "iter_messages",
    "open_recording",
    "parse_type_name",
    "playback_qos",
    "prefixes_from_environment",
    "subscription_qos",
    "summarize",
    "unknown_definition",
]
