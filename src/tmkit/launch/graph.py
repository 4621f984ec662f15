"""The value types of a node graph: what to start, how to tell it is up, when to restart.

A :class:`GraphSpec` is what a graph file (see :mod:`tmkit.launch.graph_file`) says,
validated: names are valid ROS names, paths are absolute, every ``after`` names a node
of the graph and the start order has no cycle. Durations are in seconds.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path

from tmkit.errors import SourceLocation

#: The value of an inline parameter: a scalar, or a list of scalars of one type.
ParamValue = (
    str
    | int
    | float
    | bool
    | tuple[str, ...]
    | tuple[int, ...]
    | tuple[float, ...]
    | tuple[bool, ...]
)


class RestartMode(enum.Enum):
    """When a node that exited is started again."""

    NEVER = "never"
    ON_FAILURE = "on-failure"  # after a non-zero exit status or a signal
    ALWAYS = "always"  # after any exit the launcher did not ask for


@dataclass(frozen=True)
class RestartPolicy:
    """Restart ``mode``, at most ``max_restarts`` times over the launch.

    The first restart waits ``backoff`` s; each further one waits twice as long as the
    one before, at most ``backoff_max`` s.
    """

    mode: RestartMode = RestartMode.NEVER
    max_restarts: int = 3
    backoff: float = 1.0
    backoff_max: float = 30.0


@dataclass(frozen=True)
class EndpointCheck:
    """A service, action or topic that must be there: its absolute name, and its type
    (``pkg/srv/Name``, ``pkg/action/Name`` or ``pkg/msg/Name``) when the file gives it
    (otherwise the type is read from the graph)."""

    name: str
    type: str | None = None


@dataclass(frozen=True)
class Readiness:
    """When a started node counts as up: it is on the ROS graph (``node``), it offers
    every listed service and action (a client is matched to it) and publishes every
    listed topic; all within ``timeout`` s of its start."""

    node: bool = True
    services: tuple[EndpointCheck, ...] = ()
    actions: tuple[EndpointCheck, ...] = ()
    topics: tuple[EndpointCheck, ...] = ()
    timeout: float = 30.0

    @property
    def checks_anything(self) -> bool:
        return self.node or bool(self.services or self.actions or self.topics)


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph: the executable ``package``/``executable`` (found as
    ``ros2 run`` finds it), started as node ``name`` in ``namespace``.

    ``after`` are the nodes that must be up before this one starts (the file's
    ``after:`` list, or else the node before it in the file). ``required``: the graph
    stops when this node dies for good (after its restarts).
    """

    name: str
    package: str
    executable: str
    namespace: str = "/"
    param_files: tuple[Path, ...] = ()
    parameters: tuple[tuple[str, ParamValue], ...] = ()
    arguments: tuple[str, ...] = ()
    ros_arguments: tuple[str, ...] = ()
    remappings: tuple[tuple[str, str], ...] = ()
    env: tuple[tuple[str, str], ...] = ()
    ready: Readiness = Readiness()
    restart: RestartPolicy = RestartPolicy()
    required: bool = True
    after: tuple[str, ...] = ()
    at: SourceLocation | None = field(default=None, compare=False, repr=False)
    package_at: SourceLocation | None = field(default=None, compare=False, repr=False)
    executable_at: SourceLocation | None = field(default=None, compare=False, repr=False)

    @property
    def full_name(self) -> str:
        """``/namespace/name``, as the node appears on the ROS graph."""
        return f"{'' if self.namespace == '/' else self.namespace}/{self.name}"


@dataclass(frozen=True)
class ShutdownPolicy:
    """How long stopping waits after SIGINT before SIGTERM, and after SIGTERM before
    SIGKILL (s)."""

    sigint_timeout: float = 5.0
    sigterm_timeout: float = 5.0


@dataclass(frozen=True)
class GraphSpec:
    """A validated graph file: its nodes in file order, the environment every node gets,
    and the shutdown timeouts."""

    path: Path
    nodes: tuple[NodeSpec, ...]
    env: tuple[tuple[str, str], ...] = ()
    shutdown: ShutdownPolicy = ShutdownPolicy()

    def node(self, name: str) -> NodeSpec:
        for spec in self.nodes:
            if spec.name == name:
                return spec
        raise KeyError(name)
