"""What the supervisor asks and tells: the readiness probe and reporter it is given, the
events it reports while the graph runs, and the outcome of a launch."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

from tmkit.launch.output import Stream
from tmkit.launch.resolve import ResolvedNode
from tmkit.launch.restart import ExitStatus


class EventKind(enum.Enum):
    STARTED = "started"  # a process of the node was started
    UP = "up"  # the node passed its readiness checks
    NOT_READY = "not-ready"  # it did not pass them within its timeout (it is stopped)
    EXITED = "exited"  # its process ended (status attached)
    RESTARTING = "restarting"  # its restart policy starts it again after a delay
    GAVE_UP = "gave-up"  # it ended for good (a required one stops the graph)
    SKIPPED = "skipped"  # never started: a node it starts after failed
    FAILED_TO_START = "failed-to-start"  # the executable could not be run
    SIGNALLED = "signalled"  # stopping it escalated to a harder signal
    STOPPING = "stopping"  # the graph is stopping (node is None)


@dataclass(frozen=True)
class LaunchEvent:
    """One report: its kind, the node it is about (None: the whole graph) and a
    sentence about it (``"died (killed by SIGKILL)"``)."""

    kind: EventKind
    node: str | None
    message: str
    status: ExitStatus | None = None
    pid: int | None = None


@dataclass(frozen=True)
class LaunchOutcome:
    """How a launch ended: the launcher's exit ``status`` (0: stopped on request or
    every node finished cleanly), a sentence saying why, and the node that ended it."""

    status: int
    message: str
    node: str | None = None
    exit_status: ExitStatus | None = None


class ReadinessProbe(Protocol):
    """Tells when a started node is up."""

    def started(self, node: ResolvedNode) -> None:
        """A new process of ``node`` was started (what was there before is stale)."""

    def missing(self, node: ResolvedNode) -> tuple[str, ...]:
        """What of the node's readiness is not there yet; empty when it is up."""

    def stopped(self, node: ResolvedNode) -> None:
        """The process of ``node`` has ended."""


class Reporter(Protocol):
    """Where the children's output lines and the launcher's reports go."""

    def output(self, node: str, stream: Stream, line: str) -> None: ...

    def event(self, event: LaunchEvent) -> None: ...
