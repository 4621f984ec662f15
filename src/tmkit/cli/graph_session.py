"""Running a node graph in the background of a command (``tmkit demo``).

:class:`GraphSession` starts the graph a graph file describes with the launcher's
supervisor on a thread of its own, waits until every node is up, and stops the graph
when the session ends (SIGINT, SIGTERM, SIGKILL, each after a bounded wait). Node
output goes to one log file per node; launcher reports go to a callback, so the
command can show its own progress. A node that dies while the session runs is
reported through :attr:`GraphSession.failure`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from types import TracebackType

from tmkit.launch.events import EventKind, LaunchEvent, LaunchOutcome
from tmkit.launch.graph import GraphSpec, NodeSpec, ParamValue
from tmkit.launch.output import LogFiles, Stream
from tmkit.launch.resolve import resolve_graph

Say = Callable[[str], None]


class GraphError(Exception):
    """The graph could not be brought up, or a node of it died."""


def with_parameters(
    graph: GraphSpec, overrides: Mapping[str, Mapping[str, ParamValue]]
) -> GraphSpec:
    """``graph`` with inline parameters set on its nodes (``{node: {name: value}}``)."""
    unknown = set(overrides) - {n.name for n in graph.nodes}
    if unknown:
        names = ", ".join(sorted(n.name for n in graph.nodes))
        raise GraphError(
            f"no node named {', '.join(sorted(unknown))} in {graph.path} (it has {names})"
        )
    nodes: list[NodeSpec] = []
    for node in graph.nodes:
        extra = overrides.get(node.name, {})
        kept = tuple((k, v) for k, v in node.parameters if k not in extra)
        nodes.append(dataclasses.replace(node, parameters=kept + tuple(extra.items())))
    return dataclasses.replace(graph, nodes=tuple(nodes))


class _Reporter:
    """Node output to log files only; launcher events to ``say`` and to the session."""

    def __init__(self, session: GraphSession) -> None:
        self._session = session

    def output(self, node: str, stream: Stream, line: str) -> None:
        pass  # LogFiles (given to the supervisor) keeps every line

    def event(self, event: LaunchEvent) -> None:
        self._session._on_event(event)


class GraphSession:
    """The graph of ``spec`` running in the background while the ``with`` block runs."""

    def __init__(self, spec: GraphSpec, log_dir: Path, say: Say, env: Mapping[str, str]) -> None:
        self.spec = spec
        self.log_dir = log_dir
        self._say = say
        self._env = dict(env)
        self._up: set[str] = set()
        self._changed = threading.Condition()
        self._thread: threading.Thread | None = None
        self._supervisor: object | None = None
        self._outcome: LaunchOutcome | None = None
        self._stopping = False
        self.failure: str | None = None

    # -- events from the supervisor thread ---------------------------------------------
    def _on_event(self, event: LaunchEvent) -> None:
        with self._changed:
            if event.kind is EventKind.UP and event.node:
                self._up.add(event.node)
                self._say(f"  {event.node} is up")
            elif event.kind in (EventKind.GAVE_UP, EventKind.NOT_READY, EventKind.FAILED_TO_START):
                self.failure = f"{event.node}: {event.message}"
                self._say(f"  {event.node}: {event.message}")
            elif event.kind is EventKind.EXITED and event.node:
                self._up.discard(event.node)
                if self.failure is None and not self._stopping:
                    self._say(f"  {event.node}: {event.message}")
            self._changed.notify_all()

    # -- the session -------------------------------------------------------------------
    def __enter__(self) -> GraphSession:
        from tmkit.cli.launch_cmd import ros_probe
        from tmkit.launch.supervisor import Supervisor

        resolved = resolve_graph(self.spec, self._env)
        names = [n.name for n in resolved.nodes]
        self.log_dir.mkdir(parents=True, exist_ok=True)
        logs = LogFiles(self.log_dir, names)
        ready = threading.Event()

        def supervise() -> None:
            try:
                with ros_probe() as probe:
                    supervisor = Supervisor(resolved, probe, _Reporter(self), logs)
                    self._supervisor = supervisor
                    ready.set()
                    self._outcome = supervisor.run()
            except Exception as error:  # reported to the waiting command, never lost
                self.failure = f"the launcher failed: {error}"
            finally:
                logs.close()
                ready.set()
                with self._changed:
                    self._changed.notify_all()

        self._thread = threading.Thread(target=supervise, name="graph-supervisor", daemon=True)
        self._thread.start()
        ready.wait()
        return self

    def wait_until_up(self, timeout: float) -> None:
        """Block until every node is up; :class:`GraphError` naming what is not."""
        deadline = time.monotonic() + timeout
        names = {n.name for n in self.spec.nodes}
        with self._changed:
            while not names <= self._up:
                if self.failure is not None:
                    raise GraphError(self.failure)
                if self._thread is not None and not self._thread.is_alive():
                    raise GraphError(
                        self._outcome.message if self._outcome else "the graph stopped"
                    )
                left = deadline - time.monotonic()
                if left <= 0:
                    missing = ", ".join(sorted(names - self._up))
                    raise GraphError(f"not up within {timeout:g} s: {missing}")
                self._changed.wait(min(left, 0.2))

    def check(self) -> None:
        """:class:`GraphError` if a node has died since the graph came up."""
        if self.failure is not None:
            raise GraphError(self.failure)

    def stop(self, reason: str = "the demo is done") -> LaunchOutcome | None:
        self._stopping = True
        supervisor = self._supervisor
        if supervisor is not None and self._thread is not None and self._thread.is_alive():
            supervisor.request_stop(reason)  # type: ignore[attr-defined]
            self._thread.join()
        return self._outcome

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        with contextlib.suppress(Exception):
            self.stop("the demo ended" if kind is None else "the demo failed")


@contextlib.contextmanager
def keyboard_interrupts_stop(session: GraphSession) -> Iterator[None]:
    """A first Ctrl-C stops the graph cleanly; the command sees KeyboardInterrupt."""
    try:
        yield
    except KeyboardInterrupt:
        session.stop("interrupted")
        raise
