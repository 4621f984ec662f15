"""The output of node processes: bytes cut into lines, lines prefixed with the node's
name (``[scene] ...``, coloured on a terminal), and per-node log files.
"""

from __future__ import annotations

import contextlib
import enum
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO

from tmkit.launch.errors import LaunchError

#: A line longer than this (bytes) without a newline is passed on in pieces.
MAX_LINE_BYTES = 64 * 1024
#: ANSI colours for node prefixes (bold variants of cyan, magenta, green, yellow, blue,
#: red and their normal weights), given to nodes in graph-file order.
PREFIX_COLOURS = (
    "\033[1;36m", "\033[1;35m", "\033[1;32m", "\033[1;33m", "\033[1;34m", "\033[1;31m",
    "\033[36m", "\033[35m", "\033[32m", "\033[33m", "\033[34m", "\033[31m",
)  # fmt: skip
RESET = "\033[0m"


class Stream(enum.Enum):
    STDOUT = "stdout"
    STDERR = "stderr"


class LineBuffer:
    """Collects bytes from a pipe and gives back complete lines (without newline),
    decoded as UTF-8 (bad bytes become U+FFFD)."""

    def __init__(self) -> None:
        self._pending = bytearray()

    def feed(self, data: bytes) -> list[str]:
        self._pending += data
        lines: list[str] = []
        while True:
            end = self._pending.find(b"\n")
            if end < 0:
                if len(self._pending) < MAX_LINE_BYTES:
                    break
                end = MAX_LINE_BYTES
                chunk, self._pending = self._pending[:end], self._pending[end:]
            else:
                chunk, self._pending = self._pending[:end], self._pending[end + 1 :]
            lines.append(_decode(chunk))
        return lines

    def flush(self) -> list[str]:
        """The last, unterminated line (if any): for when the pipe closed."""
        if not self._pending:
            return []
        line, self._pending = _decode(self._pending), bytearray()
        return [line]


def _decode(chunk: bytes | bytearray) -> str:
    return bytes(chunk).decode("utf-8", errors="replace").rstrip("\r")


def prefix_colours(names: Sequence[str]) -> dict[str, str]:
    """A colour per node name, in order, cycling through :data:`PREFIX_COLOURS`."""
    return {name: PREFIX_COLOURS[i % len(PREFIX_COLOURS)] for i, name in enumerate(names)}


def prefixed(name: str, line: str, colour: str | None = None) -> str:
    """``[name] line``; the prefix in ``colour`` (an ANSI sequence) when one is given."""
    if colour:
        return f"{colour}[{name}]{RESET} {line}"
    return f"[{name}] {line}"


class LogFiles:
    """``DIR/<node>.log`` for each node: its output and the launcher's reports about it,
    appended line by line (a log grows as it happens; it is never rewritten)."""

    def __init__(self, directory: Path, names: Sequence[str]) -> None:
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise LaunchError(
                f"cannot create the log directory {directory}: {error.strerror or error}"
            ) from None
        self._files: dict[str, IO[str]] = {}
        try:
            for name in names:
                path = directory / f"{name}.log"
                self._files[name] = path.open("w", encoding="utf-8", buffering=1)
        except OSError as error:
            self.close()
            raise LaunchError(
                f"cannot write logs in {directory}: {error.strerror or error}"
            ) from None

    def write(self, name: str, line: str) -> None:
        handle = self._files.get(name)
        if handle is not None:
            # A full disk loses log lines but must not stop the graph.
            with contextlib.suppress(OSError, ValueError):
                handle.write(line + "\n")

    def close(self) -> None:
        for handle in self._files.values():
            with contextlib.suppress(OSError):
                handle.close()
        self._files.clear()


def wants_colour(stream: IO[str], env: Mapping[str, str]) -> bool:
    """Colour on a terminal, unless ``NO_COLOR`` is set (https://no-color.org)."""
    return stream.isatty() and not env.get("NO_COLOR")
