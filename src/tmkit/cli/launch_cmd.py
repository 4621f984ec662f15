"""``tmkit launch [FILE]``: start the node graph a YAML file describes, and supervise it.

The graph is read and resolved first (any error is one message naming file, line and
column); then the nodes start as child processes in order, each waiting until the
nodes it starts after are up. A node is up when it is on the ROS graph and offers the
services, actions and topics its ``ready:`` lists; this module holds that check (the
only rclpy user of the launcher). Ctrl-C or SIGTERM stops every node (SIGINT, SIGTERM,
SIGKILL, each after a bounded wait); a required node that dies for good stops the graph
and the launcher exits 1 naming it. Exit status 0: stopped on request, or every node
finished cleanly (a required node that finished cleanly also stops the graph).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import shlex
import signal
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, TextIO

from tmkit.launch.errors import LaunchError
from tmkit.launch.events import EventKind, LaunchEvent
from tmkit.launch.graph_file import read_graph
from tmkit.launch.output import LogFiles, Stream, prefix_colours, prefixed, wants_colour
from tmkit.launch.resolve import ResolvedGraph, ResolvedNode, resolve_graph
from tmkit.launch.startup_order import start_order

DEFAULT_GRAPH = Path("config") / "graphs" / "default.yaml"
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: The largest domain id for which the RTPS port formula stays below 65536.
MAX_DOMAIN_ID = 232
#: Reports shown in red on a terminal (and exits with a failed status).
_ALARMS = frozenset({EventKind.GAVE_UP, EventKind.NOT_READY, EventKind.FAILED_TO_START})


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "launch",
        help="start the node graph described in a YAML file",
        description="Start the nodes of a graph file as child processes, in order, waiting "
        "until each is up; prefix their output with their names; restart them by policy; "
        "stop them all on Ctrl-C or SIGTERM.",
    )
    parser.add_argument(
        "file",
        nargs="?",
        type=Path,
        help=f"the graph file (default: {DEFAULT_GRAPH} in $TMKIT_ROOT or here)",
    )
    parser.add_argument(
        "--check", action="store_true", help="validate and resolve the graph, start nothing"
    )
    parser.add_argument(
        "--log-dir", type=Path, metavar="DIR", help="also write each node's output to DIR/NAME.log"
    )
    parser.set_defaults(run=run)


def default_graph(env: Mapping[str, str], cwd: Path) -> Path:
    """``config/graphs/default.yaml`` of the TMKit checkout (``$TMKIT_ROOT``), else here."""
    root = env.get("TMKIT_ROOT")
    return (Path(root) if root else cwd) / DEFAULT_GRAPH


def run(args: argparse.Namespace) -> int:
    path: Path = args.file or default_graph(os.environ, Path.cwd())
    graph = read_graph(path)
    colour = wants_colour(sys.stdout, os.environ)
    base_env = dict(os.environ)
    if colour:  # children write to pipes: ask ROS logging to colour anyway
        base_env.setdefault("RCUTILS_COLORIZED_OUTPUT", "1")
    resolved = resolve_graph(graph, base_env)
    check_domain_id(base_env)
    if args.check:
        print(describe_graph(resolved))
        return 0
    names = [n.name for n in resolved.nodes]
    logs = LogFiles(args.log_dir, names) if args.log_dir else None
    reporter = TerminalReporter(sys.stdout, sys.stderr, names, colour)
    from tmkit.launch.supervisor import Supervisor

    try:
        with ros_probe() as probe:
            supervisor = Supervisor(resolved, probe, reporter, logs)
            with stop_on_signals(supervisor.request_stop):
                outcome = supervisor.run()
    finally:
        if logs is not None:
            logs.close()
    reporter.say(outcome.message)
    return outcome.status


def describe_graph(graph: ResolvedGraph) -> str:
    """What ``--check`` prints: each node in start order, with its command line."""
    lines = [f"{graph.spec.path}: {len(graph.nodes)} nodes, every executable found"]
    for name in start_order(graph.spec.nodes):
        node = graph.node(name)
        spec = node.spec
        ready = spec.ready
        checks = [f"node {spec.full_name}"] if ready.node else []
        checks += [f"service {c.name}" for c in ready.services]
        checks += [f"action {c.name}" for c in ready.actions]
        checks += [f"topic {c.name}" for c in ready.topics]
        restart = spec.restart
        lines += [
            f"  {name}: after {', '.join(spec.after) or 'nothing'}; "
            f"{'required' if spec.required else 'not required'}; restart {restart.mode.value} "
            f"(at most {restart.max_restarts}, backoff {restart.backoff:g}-"
            f"{restart.backoff_max:g} s)",
            f"    up when: {', '.join(checks) or 'started'} (within {ready.timeout:g} s)",
            f"    {shlex.join(node.argv)}",
        ]
    return "\n".join(lines)


class TerminalReporter:
    """Node output to stdout/stderr as ``[name] line``; the launcher's reports to stderr
    as ``[launch] name: message``. Writes that fail (a closed pipe) are dropped: the
    graph keeps running and is still stopped cleanly."""

    def __init__(self, out: TextIO, err: TextIO, names: list[str], colour: bool) -> None:
        self._out, self._err = out, err
        self._colours = prefix_colours(names) if colour else {}

    def output(self, node: str, stream: Stream, line: str) -> None:
        target = self._out if stream is Stream.STDOUT else self._err
        self._write(target, prefixed(node, line, self._colours.get(node)))

    def event(self, event: LaunchEvent) -> None:
        if event.node is None:
            self.say(event.message)
            return
        colour = self._colours.get(event.node)
        name = f"{colour}{event.node}\033[0m" if colour else event.node
        message = event.message
        failed = event.status is not None and event.status.failed
        if self._colours and (event.kind in _ALARMS or (event.kind is EventKind.EXITED and failed)):
            message = f"\033[1;31m{message}\033[0m"
        self._write(self._err, f"[launch] {name}: {message}")

    def say(self, message: str) -> None:
        self._write(self._err, f"[launch] {message}")

    @staticmethod
    def _write(stream: TextIO, text: str) -> None:
        with contextlib.suppress(OSError, ValueError):
            stream.write(text + "\n")
            stream.flush()


@contextlib.contextmanager
def stop_on_signals(request_stop: Any) -> Iterator[None]:
    """While the block runs, SIGINT, SIGTERM and SIGHUP ask the supervisor to stop."""

    def handler(signum: int, frame: object) -> None:
        request_stop(f"{signal.Signals(signum).name} received")

    previous = {sig: signal.signal(sig, handler) for sig in _STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def ros_probe() -> Iterator[RosProbe]:
    """A :class:`RosProbe` on a hidden node of the environment's ROS domain."""
    try:
        import rclpy
        from rclpy.context import Context
        from rclpy.signals import SignalHandlerOptions
    except ImportError as error:
        raise LaunchError(
            f"cannot import rclpy ({error})", expected="a ROS 2 environment (source scripts/env.sh)"
        ) from None
    context = Context()
    try:
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as error:  # rclpy raises its own types for a bad domain id, rmw, ...
        raise LaunchError(f"cannot join the ROS graph: {error}") from None
    try:
        node = rclpy.create_node(
            f"_tmkit_launch_{os.getpid()}",
            context=context,
            enable_rosout=False,
            start_parameter_services=False,
        )
        try:
            probe = RosProbe(node)
            yield probe
            probe.close()
        finally:
            node.destroy_node()
    finally:
        context.try_shutdown()


def check_domain_id(env: Mapping[str, str]) -> None:
    """Refuse a ``ROS_DOMAIN_ID`` DDS cannot use (it would end the process in rmw)."""
    text = env.get("ROS_DOMAIN_ID", "").strip()
    if text and not (text.isdigit() and int(text) <= MAX_DOMAIN_ID):
        raise LaunchError(
            f"ROS_DOMAIN_ID={text!r} cannot be used",
            expected=f"an integer from 0 to {MAX_DOMAIN_ID} (DDS ports run out above it)",
        )


def _gids(infos: list[Any], spec_name: str, namespace: str) -> set[tuple[int, ...]]:
    return {
        tuple(i.endpoint_gid)
        for i in infos
        if i.node_name == spec_name and i.node_namespace == namespace
    }


def _import_type(type_name: str) -> Any | None:
    """The Python class of ``pkg/kind/Name``, or None when it is not installed here."""
    package, kind, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError, ValueError):
        return None


class RosProbe:
    """Readiness over the ROS graph, without spinning (graph queries only).

    A node is up when it is on the graph; a service when a client of it is matched
    (``wait_for_service``'s test) and the node's own server endpoint is there; an action
    likewise (``ActionClient.wait_for_server``'s test); a topic when the node publishes
    it. A killed process stays on the DDS graph until its lease runs out (20 s with
    Fast DDS), so each check needs an endpoint that was not there when the process
    started: a restarted node is not mistaken for its dead predecessor.
    """

    def __init__(self, node: Any) -> None:
        self._node = node
        self._stale: dict[str, dict[str, set[tuple[int, ...]]]] = {}
        self._clients: dict[str, dict[str, Any]] = {}

    def _endpoints(self, node: ResolvedNode) -> dict[str, set[tuple[int, ...]]]:
        spec, graph = node.spec, self._node
        found = {
            "node": _gids(graph.get_publishers_info_by_topic("/rosout"), spec.name, spec.namespace)
        }
        for check in spec.ready.services:
            infos = graph.get_subscriptions_info_by_topic(f"rq{check.name}Request", no_mangle=True)
            found[f"service {check.name}"] = _gids(infos, spec.name, spec.namespace)
        for check in spec.ready.actions:
            topic = f"rq{check.name}/_action/send_goalRequest"
            infos = graph.get_subscriptions_info_by_topic(topic, no_mangle=True)
            found[f"action {check.name}"] = _gids(infos, spec.name, spec.namespace)
        for check in spec.ready.topics:
            infos = graph.get_publishers_info_by_topic(check.name)
            found[f"topic {check.name}"] = _gids(infos, spec.name, spec.namespace)
        return found

    def started(self, node: ResolvedNode) -> None:
        self.stopped(node)
        self._stale[node.name] = self._endpoints(node)

    def stopped(self, node: ResolvedNode) -> None:
        for key, client in self._clients.pop(node.name, {}).items():
            self._destroy(key, client)

    def close(self) -> None:
        for clients in self._clients.values():
            for key, client in clients.items():
                self._destroy(key, client)
        self._clients.clear()

    def _destroy(self, key: str, client: Any) -> None:
        if key.startswith("service "):
            self._node.destroy_client(client)
        else:
            client.destroy()

    def missing(self, node: ResolvedNode) -> tuple[str, ...]:
        spec = node.spec
        stale = self._stale.get(node.name, {})
        now = self._endpoints(node)
        missing: list[str] = []
        if spec.ready.node:
            names = self._node.get_node_names_and_namespaces()
            on_graph = (spec.name, spec.namespace) in names
            fresh = bool(now["node"] - stale.get("node", set()))
            # A node without a /rosout publisher counts once its predecessor is gone.
            if not on_graph or not (fresh or not (now["node"] & stale.get("node", set()))):
                missing.append(f"node {spec.full_name} on the graph")
        for kind, checks in (("service", spec.ready.services), ("action", spec.ready.actions)):
            for check in checks:
                key = f"{kind} {check.name}"
                # The server endpoints are looked up by their DDS names (rq/...Request);
                # an rmw without those still passes once a client is matched, unless a
                # stale server was seen at the start.
                old = stale.get(key, set())
                fresh = bool(now[key] - old) or not old
                if not fresh or not self._matched(node, kind, check):
                    missing.append(key)
        for check in spec.ready.topics:
            key = f"topic {check.name}"
            if not (now[key] - stale.get(key, set())):
                missing.append(key)
        return tuple(missing)

    def _matched(self, node: ResolvedNode, kind: str, check: Any) -> bool:
        """Whether a client of the service (action) is matched to a server."""
        clients = self._clients.setdefault(node.name, {})
        key = f"{kind} {check.name}"
        if key not in clients:
            type_name = check.type or self._graph_type(kind, check.name)
            cls = _import_type(type_name) if type_name else None
            if cls is None:  # not importable here: the server endpoint must do
                return type_name is not None
            if kind == "service":
                clients[key] = self._node.create_client(cls, check.name)
            else:
                from rclpy.action import ActionClient

                clients[key] = ActionClient(self._node, cls, check.name)
        client = clients[key]
        return bool(client.service_is_ready() if kind == "service" else client.server_is_ready())

    def _graph_type(self, kind: str, name: str) -> str | None:
        if kind == "service":
            pairs = self._node.get_service_names_and_types()
        else:
            from rclpy.action import get_action_names_and_types

            pairs = get_action_names_and_types(self._node)
        for found, types in pairs:
            if found == name and types:
                return str(types[0])
        return None
