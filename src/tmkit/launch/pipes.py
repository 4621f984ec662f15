"""The output pipes of one child process, read without blocking and cut into lines."""

from __future__ import annotations

import contextlib
import os
import selectors
import subprocess
from collections.abc import Callable
from typing import IO

from tmkit.launch.output import LineBuffer, Stream

#: How much is read from a pipe at once (bytes).
READ_SIZE = 65536


class ChildPipes:
    """A child's stdout and stderr, registered with ``selector`` (with this object as
    the key's data). Each complete line goes to ``on_line(stream, line)``."""

    def __init__(
        self,
        selector: selectors.BaseSelector,
        popen: subprocess.Popen[bytes],
        on_line: Callable[[Stream, str], None],
    ) -> None:
        self._selector = selector
        self._on_line = on_line
        # fd -> (stream, line buffer, file): the file object owns the fd and closes it.
        self._open: dict[int, tuple[Stream, LineBuffer, IO[bytes]]] = {}
        for pipe, stream in ((popen.stdout, Stream.STDOUT), (popen.stderr, Stream.STDERR)):
            if pipe is not None:
                self._open[pipe.fileno()] = (stream, LineBuffer(), pipe)
                selector.register(pipe.fileno(), selectors.EVENT_READ, self)

    def read(self, fd: int) -> None:
        """Take what ``fd`` has now (the selector said it is readable)."""
        if fd in self._open:
            self._drain(fd, final=False)

    def drain(self) -> None:
        """Take everything left (the process has ended) and close both pipes."""
        for fd in list(self._open):
            self._drain(fd, final=True)

    def close(self) -> None:
        """Close both pipes without reading them."""
        for fd, (_, _, pipe) in list(self._open.items()):
            with contextlib.suppress(KeyError, ValueError):
                self._selector.unregister(fd)
            with contextlib.suppress(OSError):
                pipe.close()
        self._open.clear()

    def _drain(self, fd: int, final: bool) -> None:
        stream, buffer, pipe = self._open[fd]
        while True:
            try:
                data: bytes | None = os.read(fd, READ_SIZE)
            except BlockingIOError:
                data = None
            except OSError:
                data = b""
            if data:
                for line in buffer.feed(data):
                    self._on_line(stream, line)
                continue
            if data is None and not final:
                return  # nothing more for now
            for line in buffer.flush():  # end of file (or the process is gone)
                self._on_line(stream, line)
            self._selector.unregister(fd)
            pipe.close()
            del self._open[fd]
            return
