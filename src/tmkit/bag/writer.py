"""The chunked, compressed MCAP writer of recordings (profile ``ros2``).

Each topic is a channel with message encoding ``cdr``, a ``ros2msg`` schema per type
(see :mod:`tmkit.bag.definitions`) and the metadata rosbag2 writes:
``offered_qos_profiles`` (see :mod:`tmkit.bag.qos`) and ``topic_type_hash``. Messages
go into chunks that close when they hold ``chunk_bytes`` of records or when they are
``chunk_seconds`` old, whichever comes first; a closed chunk is compressed and handed
to the operating system at once (the file is written without user-space buffering), so
a recorder killed outright leaves a file readable up to its last closed chunk.
:meth:`BagWriter.close` writes the summary: schemas, channels, the Statistics record,
chunk indexes and summary offsets.

The writer does no timekeeping of its own: callers pass the monotonic time ``now_ns``.
It is used by one thread.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, IndexType, Writer

from tmkit import __version__
from tmkit.bag.definitions import MessageDefinition
from tmkit.bag.errors import BagError
from tmkit.bag.output import create_exclusive, describe_os_error, write_all
from tmkit.bag.qos import QosProfile, encode_offered_qos
from tmkit.errors import one_of

PROFILE = "ros2"
MESSAGE_ENCODING = "cdr"
COMPRESSIONS = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
#: Bytes of a Message record besides its data (opcode, length, channel id, sequence,
#: log time, publish time).
MESSAGE_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8
#: The mcap library's own size limit, unreachable: chunks are closed here.
_NEVER = 2**62
_T = TypeVar("_T")


@dataclass(frozen=True)
class WriterOptions:
    """How a recording is chunked and compressed: ``compression`` is ``zstd``, ``lz4``
    or ``none``; a chunk closes at ``chunk_bytes`` of records (B) or ``chunk_seconds``
    after its first message (s)."""

    compression: str = "zstd"
    chunk_bytes: int = 4 * 1024 * 1024
    chunk_seconds: float = 1.0

    def __post_init__(self) -> None:
        if self.compression not in COMPRESSIONS:
            raise BagError(
                f"compression '{self.compression}' is not supported", expected=one_of(COMPRESSIONS)
            )
        if self.chunk_bytes < 1024:
            raise BagError(f"chunk_bytes is {self.chunk_bytes}", expected="at least 1024 bytes")
        if not self.chunk_seconds > 0.0:
            raise BagError(f"chunk_seconds is {self.chunk_seconds}", expected="more than 0 s")


@dataclass(frozen=True)
class TopicSpec:
    """A recorded topic: its name, the schema of its type, the QoS of the publishers
    the recorder saw, and the type's hash (``RIHS01_...``, empty when unknown)."""

    topic: str
    definition: MessageDefinition
    offered_qos: tuple[QosProfile, ...] = ()
    type_hash: str = ""


@dataclass
class WriterCounts:
    """What has been written so far: messages added, and those in closed chunks (which a
    killed recorder keeps)."""

    messages: int = 0
    chunks: int = 0
    messages_in_closed_chunks: int = 0
    per_channel: dict[int, int] = field(default_factory=dict)


class _DirectSink:
    """A write-only stream straight to a file descriptor (no user-space buffer)."""

    def __init__(self, fd: int) -> None:
        self._fd = fd
        self._position = 0

    def write(self, data: bytes | memoryview) -> int:
        write_all(self._fd, data)
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        """Nothing is buffered."""


class BagWriter:
    """Writes one MCAP recording; create it with :meth:`create`."""

    def __init__(self, path: Path, fd: int, options: WriterOptions) -> None:
        self.path = path
        self.options = options
        self.counts = WriterCounts()
        self._fd: int | None = fd
        self._failure: BagError | None = None
        self._schemas: dict[str, int] = {}
        self._chunk_bytes = 0
        self._chunk_opened_ns: int | None = None
        self._open_chunk_messages = 0
        self._mcap = Writer(
            _DirectSink(fd),  # type: ignore[arg-type]
            chunk_size=_NEVER,
            compression=COMPRESSIONS[options.compression],
            index_types=IndexType.ALL,
            enable_crcs=True,
        )
        self._guard(lambda: self._mcap.start(profile=PROFILE, library=self.library()))

    @classmethod
    def create(cls, path: Path, options: WriterOptions) -> BagWriter:
        """Start a recording at ``path`` or its next free name (see :mod:`tmkit.bag.output`)."""
        taken, fd = create_exclusive(Path(path))
        return cls(taken, fd, options)

    @staticmethod
    def library() -> str:
        return f"tmkit {__version__}; {LIBRARY_IDENTIFIER}"

    @property
    def failed(self) -> BagError | None:
        """The write error that stopped this writer, if one did."""
        return self._failure

    def add_topic(self, spec: TopicSpec) -> int:
        """Register a topic; returns its channel id. A type's schema is written once."""
        definition = spec.definition
        schema_id = self._schemas.get(definition.type_name)
        if schema_id is None:
            data = definition.text.encode("utf-8")
            schema_id = self._guard(
                lambda: self._mcap.register_schema(definition.type_name, definition.encoding, data)
            )
            self._schemas[definition.type_name] = schema_id
            self._chunk_bytes += len(data) + 64
        metadata = {
            "offered_qos_profiles": encode_offered_qos(spec.offered_qos),
            "topic_type_hash": spec.type_hash,
        }
        channel_id: int = self._guard(
            lambda: self._mcap.register_channel(
                spec.topic, MESSAGE_ENCODING, schema_id, metadata=metadata
            )
        )
        self.counts.per_channel[channel_id] = 0
        self._chunk_bytes += len(spec.topic) + sum(len(k) + len(v) for k, v in metadata.items())
        return channel_id

    def write(
        self,
        channel_id: int,
        log_time_ns: int,
        publish_time_ns: int,
        data: bytes,
        now_ns: int,
        sequence: int = 0,
    ) -> None:
        """Add one serialized message; closes the chunk when it is full."""
        if self._chunk_opened_ns is None:
            self._chunk_opened_ns = now_ns
        self._guard(
            lambda: self._mcap.add_message(
                channel_id,
                log_time=log_time_ns,
                data=data,
                publish_time=publish_time_ns,
                sequence=sequence & 0xFFFFFFFF,
            )
        )
        self.counts.messages += 1
        self.counts.per_channel[channel_id] += 1
        self._open_chunk_messages += 1
        self._chunk_bytes += MESSAGE_OVERHEAD + len(data)
        if self._chunk_bytes >= self.options.chunk_bytes:
            self.close_chunk()

    def close_chunk_if_due(self, now_ns: int) -> bool:
        """Close the open chunk if it is ``chunk_seconds`` old; whether one was closed."""
        opened = self._chunk_opened_ns
        if opened is None or now_ns - opened < self.options.chunk_seconds * 1e9:
            return False
        self.close_chunk()
        return True

    def close_chunk(self) -> None:
        """Compress the open chunk (if it holds messages) and write it to the file."""
        if self._open_chunk_messages:
            self._guard(self._mcap.flush)
            self.counts.chunks += 1
            self.counts.messages_in_closed_chunks += self._open_chunk_messages
        self._open_chunk_messages = 0
        self._chunk_bytes = 0
        self._chunk_opened_ns = None

    def close(self) -> None:
        """Close the last chunk and write the summary; the file is then complete. After a
        write error it only closes the file (what was written stays readable)."""
        if self._fd is None:
            return
        try:
            if self._failure is None:
                self.close_chunk()
                self._guard(self._mcap.finish)
        finally:
            fd, self._fd = self._fd, None
            try:
                os.close(fd)
            except OSError as error:
                raise BagError(f"{self.path}: cannot close: {describe_os_error(error)}") from error

    def _guard(self, action: Callable[[], _T]) -> _T:
        if self._failure is not None:
            raise self._failure
        if self._fd is None:
            raise BagError(f"{self.path}: the recording is already closed")
        try:
            return action()
        except OSError as error:
            self._failure = BagError(
                f"{self.path}: cannot write: {describe_os_error(error)}; the file is readable up "
                f"to its last complete chunk ({self.counts.chunks} chunks, "
                f"{self.counts.messages_in_closed_chunks} messages)"
            )
            raise self._failure from error
