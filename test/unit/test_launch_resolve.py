"""Resolution as ``ros2 run`` does it: the first ament prefix listing the package, then
``lib/<pkg>/<exe>``; and each node's exact command line and environment."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.ament import PLAIN_PROCESS, make_prefix

from tmkit.launch import LaunchError, read_graph, resolve_graph
from tmkit.launch.resolve import ament_prefixes, known_packages, package_executables

GRAPH = """\
env: {SHARED: graph, BOTH: graph}
nodes:
  - name: scene
    package: pkg_a
    executable: tool
    namespace: /robot
    arguments: [--flag, "two words"]
    param_files: [p.yaml]
    parameters: {rate: 5, label: "on"}
    remappings: {chatter: /talk}
    ros_arguments: [--log-level, debug]
    env: {BOTH: node}
"""


@pytest.fixture
def prefixes(tmp_path: Path) -> tuple[Path, Path]:
    first = make_prefix(tmp_path / "first", {"pkg_a": {"tool": PLAIN_PROCESS, "other": ""}})
    second = make_prefix(tmp_path / "second", {"pkg_a": {"tool": ""}, "pkg_b": {"x": ""}})
    (first / "lib" / "pkg_a" / "data.txt").write_text("not executable")
    return first, second


def graph_file(tmp_path: Path, text: str = GRAPH) -> Path:
    (tmp_path / "p.yaml").write_text("scene:\n  ros__parameters: {rate: 1}\n")
    path = tmp_path / "graph.yaml"
    path.write_text(text)
    return path


def env_of(*prefixes: Path) -> dict[str, str]:
    return {"AMENT_PREFIX_PATH": ":".join(str(p) for p in prefixes), "SHARED": "base"}


def test_the_first_prefix_listing_the_package_wins(
    tmp_path: Path, prefixes: tuple[Path, Path]
) -> None:
    first, second = prefixes
    graph = resolve_graph(read_graph(graph_file(tmp_path)), env_of(first, second))
    assert graph.node("scene").executable == first / "lib" / "pkg_a" / "tool"
    graph = resolve_graph(read_graph(graph_file(tmp_path)), env_of(second, first))
    assert graph.node("scene").executable == second / "lib" / "pkg_a" / "tool"
    assert ament_prefixes({"AMENT_PREFIX_PATH": f"{first}::{second}"}) == (first, second)
    assert known_packages([first, second]) == ["pkg_a", "pkg_b"]
    assert package_executables(first, "pkg_a") == ["other", "tool"]  # data.txt is not one


def test_the_command_line_follows_ros2_run_and_ros_args(
    tmp_path: Path, prefixes: tuple[Path, Path]
) -> None:
    node = resolve_graph(read_graph(graph_file(tmp_path)), env_of(*prefixes)).node("scene")
    assert node.argv == (
        str(prefixes[0] / "lib" / "pkg_a" / "tool"),
        "--flag",
        "two words",
        "--ros-args",
        "-r",
        "__node:=scene",
        "-r",
        "__ns:=/robot",
        "--params-file",
        str((tmp_path / "p.yaml").resolve()),
        "-p",
        "rate:=5",
        "-p",
        'label:="on"',
        "-r",
        "chatter:=/talk",
        "--log-level",
        "debug",
    )


def test_environment_precedence_is_base_then_graph_then_node(
    tmp_path: Path, prefixes: tuple[Path, Path]
) -> None:
    env = dict(resolve_graph(read_graph(graph_file(tmp_path)), env_of(*prefixes)).nodes[0].env)
    assert env["SHARED"] == "graph" and env["BOTH"] == "node"
    assert env["PYTHONUNBUFFERED"] == "1"
    base = {**env_of(*prefixes), "PYTHONUNBUFFERED": "0"}
    env = dict(resolve_graph(read_graph(graph_file(tmp_path)), base).nodes[0].env)
    assert env["PYTHONUNBUFFERED"] == "0"  # the caller's setting is kept


def test_unknown_package_names_its_line_and_the_closest_packages(
    tmp_path: Path, prefixes: tuple[Path, Path]
) -> None:
    path = graph_file(tmp_path, GRAPH.replace("package: pkg_a", "package: pkg_c"))
    with pytest.raises(LaunchError) as caught:
        resolve_graph(read_graph(path), env_of(*prefixes))
    error = caught.value
    assert "unknown package 'pkg_c'" in error.message
    assert error.location is not None and (error.location.line, error.location.column) == (4, 14)
    assert error.expected is not None and "pkg_a" in error.expected and "pkg_b" in error.expected
    with pytest.raises(LaunchError, match="AMENT_PREFIX_PATH is empty"):
        resolve_graph(read_graph(path), {})


def test_unknown_executable_lists_what_the_package_has(
    tmp_path: Path, prefixes: tuple[Path, Path]
) -> None:
    for exe, problem in (("tol", "does not exist"), ("data.txt", "is not executable")):
        path = graph_file(tmp_path, GRAPH.replace("executable: tool", f"executable: {exe}"))
        with pytest.raises(LaunchError) as caught:
            resolve_graph(read_graph(path), env_of(*prefixes))
        error = caught.value
        assert f"package 'pkg_a' has no executable '{exe}'" in error.message
        assert problem in error.message
        assert error.location is not None and error.location.line == 5
        assert error.expected is not None and "tool" in error.expected
    bare = make_prefix(tmp_path / "bare", {"empty_pkg": {}})
    path = graph_file(tmp_path, GRAPH.replace("package: pkg_a", "package: empty_pkg"))
    with pytest.raises(LaunchError, match="has no executable") as caught:
        resolve_graph(read_graph(path), env_of(bare))
    assert caught.value.expected is not None and "has none" in caught.value.expected
