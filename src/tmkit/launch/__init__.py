"""The graph launcher's ROS-free core: graph files, resolution, and process supervision.

- :func:`read_graph` reads and validates a graph file into a :class:`GraphSpec`;
- :func:`resolve_graph` finds each node's executable (as ``ros2 run`` does) and builds
  its command line and environment, giving a :class:`ResolvedGraph`;
- :class:`Supervisor` runs a resolved graph: start in order, wait until up, pass output
  on, restart by policy, stop cleanly. Readiness comes from a :class:`ReadinessProbe`
  (the ROS one is in ``tmkit.cli.launch_cmd``), reports go to a :class:`Reporter`.
"""

from tmkit.launch.errors import LaunchError
from tmkit.launch.events import EventKind, LaunchEvent, LaunchOutcome, ReadinessProbe, Reporter
from tmkit.launch.graph import (
    EndpointCheck,
    GraphSpec,
    NodeSpec,
    Readiness,
    RestartMode,
    RestartPolicy,
    ShutdownPolicy,
)
from tmkit.launch.graph_file import read_graph
from tmkit.launch.resolve import ResolvedGraph, ResolvedNode, resolve_graph

__all__ = [
    "EndpointCheck",
    "EventKind",
    "GraphSpec",
    "LaunchError",
    "LaunchEvent",
    "LaunchOutcome",
    "NodeSpec",
    "Readiness",
    "ReadinessProbe",
    "Reporter",
    "ResolvedGraph",
    "ResolvedNode",
    "RestartMode",
    "RestartPolicy",
    "ShutdownPolicy",
    "read_graph",
    "resolve_graph",
]
