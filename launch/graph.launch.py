"""Start a TMKit node graph with ``ros2 launch`` (for full ROS 2 installs)::

    ros2 launch launch/graph.launch.py graph:=config/graphs/default.yaml

It reads the same graph file as ``tmkit launch`` (with the same validation) and starts
each node as a ``launch_ros`` Node: same package, executable, name, namespace,
parameter files and inline parameters, arguments, remappings and environment. The
restart policy becomes ``respawn`` (delay: the policy's first backoff; at most
``max_restarts`` times), and a required node shuts the launch down once it exits for
good. The shutdown timeouts become ``sigterm_timeout``/``sigkill_timeout``.

What only ``tmkit launch`` does: wait for each node's readiness before starting the
nodes after it (here every node starts at once, in start order), grow the backoff, and
tell "on-failure" from "always" (launch respawns after any exit).

``tmkit`` must be importable (``pip install -e .`` of this repository, or this
checkout's ``src`` is used).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, NamedTuple

DEFAULT_GRAPH = Path(__file__).resolve().parents[1] / "config" / "graphs" / "default.yaml"


class NodeDescription(NamedTuple):
    """One node for launch_ros: ``kwargs`` for ``launch_ros.actions.Node``; whether it
    is ``required``; how many exits it may have before it is gone for good.

    (A NamedTuple, not a dataclass: ros2 launch loads this file without registering it
    in ``sys.modules``, which dataclasses need.)"""

    name: str
    kwargs: dict[str, Any]
    required: bool
    exits_before_gone: int


def _tmkit() -> Any:
    try:
        import tmkit.launch
    except ImportError:  # a checkout without `pip install -e .`
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
        import tmkit.launch
    return tmkit.launch


def _param_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def node_descriptions(graph: Any) -> list[NodeDescription]:
    """The launch_ros description of each node of ``graph`` (a ``GraphSpec``), in
    start order. Pure: it needs neither launch nor launch_ros."""
    from tmkit.launch.graph import RestartMode
    from tmkit.launch.startup_order import start_order

    described = []
    for name in start_order(graph.nodes):
        spec = graph.node(name)
        parameters: list[Any] = [str(path) for path in spec.param_files]
        if spec.parameters:
            parameters.append({k: _param_value(v) for k, v in spec.parameters})
        respawn = spec.restart.mode is not RestartMode.NEVER
        kwargs: dict[str, Any] = {
            "package": spec.package,
            "executable": spec.executable,
            "name": spec.name,
            "namespace": spec.namespace,
            "parameters": parameters,
            "arguments": list(spec.arguments),
            "ros_arguments": list(spec.ros_arguments),
            "remappings": list(spec.remappings),
            "additional_env": {**dict(graph.env), **dict(spec.env)},
            "output": "screen",
            "respawn": respawn,
            "sigterm_timeout": str(graph.shutdown.sigint_timeout),
            "sigkill_timeout": str(graph.shutdown.sigterm_timeout),
        }
        if respawn:
            kwargs["respawn_delay"] = spec.restart.backoff
            kwargs["respawn_max_retries"] = spec.restart.max_restarts
        exits = spec.restart.max_restarts + 1 if respawn else 1
        described.append(NodeDescription(spec.name, kwargs, spec.required, exits))
    return described


def _shutdown_when_gone(description: NodeDescription) -> Any:
    """An ``on_exit`` callback: the launch shuts down at the node's last allowed exit."""
    from launch.actions import EmitEvent
    from launch.events import Shutdown

    exits = [0]

    def on_exit(event: Any, context: Any) -> Any:
        exits[0] += 1
        if context.is_shutdown or exits[0] < description.exits_before_gone:
            return None
        reason = f"required node '{description.name}' exited (code {event.returncode})"
        return [EmitEvent(event=Shutdown(reason=reason))]

    return on_exit


def _launch_setup(context: Any) -> list[Any]:
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    launch_core = _tmkit()
    path = Path(LaunchConfiguration("graph").perform(context))
    try:
        graph = launch_core.read_graph(path)
    except launch_core.LaunchError as error:
        raise RuntimeError(str(error)) from None
    actions = []
    for description in node_descriptions(graph):
        on_exit = _shutdown_when_gone(description) if description.required else None
        actions.append(Node(**description.kwargs, on_exit=on_exit))
    return actions


def generate_launch_description() -> Any:
    import launch.actions

    return launch.LaunchDescription(
        [
            launch.actions.DeclareLaunchArgument(
                "graph", default_value=str(DEFAULT_GRAPH), description="the graph file"
            ),
            launch.actions.OpaqueFunction(function=_launch_setup),
        ]
    )
