"""From a graph to the exact processes to start: executables found as ``ros2 run``
finds them, and each node's command line and environment.

``ros2 run PKG EXE`` looks up the package in the ament resource index of each prefix
in ``AMENT_PREFIX_PATH`` (the first prefix holding
``share/ament_index/resource_index/packages/PKG`` wins), then runs the executable file
``<prefix>/lib/PKG/EXE``. A node starts as::

    EXE [arguments...] --ros-args -r __node:=NAME [-r __ns:=NS] [--params-file F]...
        [-p name:=value]... [-r from:=to]... [ros_arguments...]

Inline parameters come after the parameter files, so they override them.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from tmkit.errors import one_of
from tmkit.launch.errors import LaunchError
from tmkit.launch.graph import GraphSpec, NodeSpec
from tmkit.launch.params import format_param_value

_INDEX = Path("share") / "ament_index" / "resource_index" / "packages"
#: Variables every node gets unless the environment sets them: Python nodes write their
#: output at once (not in 8 KiB blocks) so their lines reach the log as they happen.
NODE_ENV_DEFAULTS = (("PYTHONUNBUFFERED", "1"),)


@dataclass(frozen=True)
class ResolvedNode:
    """A node ready to start: its spec, executable, full command line and environment."""

    spec: NodeSpec
    executable: Path
    argv: tuple[str, ...]
    env: tuple[tuple[str, str], ...]

    @property
    def name(self) -> str:
        return self.spec.name


@dataclass(frozen=True)
class ResolvedGraph:
    """Every node of a graph, resolved, in file order."""

    spec: GraphSpec
    nodes: tuple[ResolvedNode, ...]

    def node(self, name: str) -> ResolvedNode:
        for node in self.nodes:
            if node.name == name:
                return node
        raise KeyError(name)


def ament_prefixes(env: Mapping[str, str]) -> tuple[Path, ...]:
    """The prefixes of ``AMENT_PREFIX_PATH`` in ``env``, in search order."""
    return tuple(Path(p) for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p)


def package_prefix(package: str, prefixes: Sequence[Path]) -> Path | None:
    """The first prefix whose ament index lists ``package``, or None."""
    if not package or "/" in package or package in (".", ".."):
        return None
    for prefix in prefixes:
        if (prefix / _INDEX / package).is_file():
            return prefix
    return None


def known_packages(prefixes: Sequence[Path]) -> list[str]:
    """Every package name in the ament indexes of ``prefixes``."""
    names: set[str] = set()
    for prefix in prefixes:
        index = prefix / _INDEX
        if index.is_dir():
            names.update(p.name for p in index.iterdir() if not p.name.startswith("."))
    return sorted(names)


def package_executables(prefix: Path, package: str) -> list[str]:
    """The executables ``ros2 run`` offers for ``package`` installed in ``prefix``."""
    folder = prefix / "lib" / package
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if _is_executable(p))


def _is_executable(path: Path) -> bool:
    return path.is_file() and os.access(path, os.X_OK)


def _closest(name: str, names: Sequence[str]) -> str:
    close = difflib.get_close_matches(name, names, n=5, cutoff=0.6)
    return f"one of: {', '.join(close)} (closest of {len(names)})" if close else one_of(names)


def find_executable(spec: NodeSpec, prefixes: Sequence[Path]) -> Path:
    """``<prefix>/lib/<package>/<executable>`` for ``spec``, or a :class:`LaunchError`
    at the file position of the unknown package or executable."""
    if not prefixes:
        raise LaunchError(
            f"cannot find package '{spec.package}': AMENT_PREFIX_PATH is empty",
            location=spec.package_at,
            expected="a sourced workspace (source scripts/env.sh)",
        )
    prefix = package_prefix(spec.package, prefixes)
    if prefix is None:
        raise LaunchError(
            f"unknown package '{spec.package}' (not in the ament index of AMENT_PREFIX_PATH)",
            location=spec.package_at,
            expected=_closest(spec.package, known_packages(prefixes)),
        )
    path = prefix / "lib" / spec.package / spec.executable
    offered = package_executables(prefix, spec.package)
    if "/" in spec.executable or not _is_executable(path):
        problem = "is not executable" if path.is_file() else "does not exist"
        raise LaunchError(
            f"package '{spec.package}' has no executable '{spec.executable}' ({path} {problem})",
            location=spec.executable_at,
            expected=_closest(spec.executable, offered)
            if offered
            else f"an executable in {prefix / 'lib' / spec.package} (the package has none)",
        )
    return path


def node_argv(spec: NodeSpec, executable: Path) -> tuple[str, ...]:
    """The command line that starts ``spec`` from ``executable``."""
    argv = [str(executable), *spec.arguments, "--ros-args", "-r", f"__node:={spec.name}"]
    if spec.namespace != "/":
        argv += ["-r", f"__ns:={spec.namespace}"]
    for path in spec.param_files:
        argv += ["--params-file", str(path)]
    for name, value in spec.parameters:
        argv += ["-p", f"{name}:={format_param_value(value)}"]
    for source, target in spec.remappings:
        argv += ["-r", f"{source}:={target}"]
    argv += spec.ros_arguments
    return tuple(argv)


def node_env(graph: GraphSpec, spec: NodeSpec, base: Mapping[str, str]) -> dict[str, str]:
    """``base`` with the defaults it lacks, then the graph's env, then the node's."""
    env = dict(NODE_ENV_DEFAULTS)
    env.update(base)
    env.update(graph.env)
    env.update(spec.env)
    return env


def resolve_graph(graph: GraphSpec, base_env: Mapping[str, str]) -> ResolvedGraph:
    """Resolve every node of ``graph`` against ``base_env`` (its ``AMENT_PREFIX_PATH``)."""
    nodes: list[ResolvedNode] = []
    for spec in graph.nodes:
        env = node_env(graph, spec, base_env)
        executable = find_executable(spec, ament_prefixes(env))
        nodes.append(
            ResolvedNode(
                spec=spec,
                executable=executable,
                argv=node_argv(spec, executable),
                env=tuple(sorted(env.items())),
            )
        )
    return ResolvedGraph(spec=graph, nodes=tuple(nodes))
