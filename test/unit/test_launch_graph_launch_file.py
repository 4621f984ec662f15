"""launch/graph.launch.py: its pure part maps a graph to launch_ros Node arguments, and
the file imports without launch/launch_ros (which are not installed here)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

from tmkit.launch import read_graph

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "launch" / "graph.launch.py"


def load_launch_file() -> ModuleType:
    spec = importlib.util.spec_from_file_location("graph_launch", LAUNCH_FILE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GRAPH = """\
env: {A: graph, B: graph}
shutdown: {sigint_timeout: 3, sigterm_timeout: 2}
nodes:
  - name: planner
    package: tmkit_planner
    executable: planner_node
    after: [scene]
    restart: {policy: on-failure, max_restarts: 4, backoff: 0.5}
    required: false
  - name: scene
    package: tmkit_scene
    executable: scene_node
    after: []
    namespace: robot
    param_files: [scene.yaml]
    parameters: {rate: 5, frames: [a, b], nested: {x: 1.5}}
    arguments: [--verbose]
    ros_arguments: [--log-level, debug]
    remappings: {joint_states: /js}
    env: {B: node}
"""


def test_the_launch_file_imports_without_launch_installed() -> None:
    # The point of this test here: ROS's launch package is not installed. (`python -m
    # pytest` puts the checkout on sys.path, where launch/ is a namespace package.)
    spec = importlib.util.find_spec("launch")
    assert spec is None or (spec.origin is None and spec.loader is None)
    module = load_launch_file()
    assert module.DEFAULT_GRAPH.name == "default.yaml"
    with pytest.raises(ImportError):
        module.generate_launch_description()


def test_nodes_map_to_launch_ros_arguments_in_start_order(tmp_path: Path) -> None:
    (tmp_path / "scene.yaml").write_text("scene:\n  ros__parameters: {rate: 1}\n")
    (tmp_path / "graph.yaml").write_text(GRAPH)
    described = load_launch_file().node_descriptions(read_graph(tmp_path / "graph.yaml"))
    assert [d.name for d in described] == ["scene", "planner"]
    scene, planner = described
    assert scene.kwargs == {
        "package": "tmkit_scene",
        "executable": "scene_node",
        "name": "scene",
        "namespace": "/robot",
        "parameters": [
            str((tmp_path / "scene.yaml").resolve()),
            {"rate": 5, "frames": ["a", "b"], "nested.x": 1.5},
        ],
        "arguments": ["--verbose"],
        "ros_arguments": ["--log-level", "debug"],
        "remappings": [("joint_states", "/js")],
        "additional_env": {"A": "graph", "B": "node"},
        "output": "screen",
        "respawn": False,
        "sigterm_timeout": "3.0",
        "sigkill_timeout": "2.0",
    }
    assert (scene.required, scene.exits_before_gone) == (True, 1)
    assert planner.kwargs["respawn"] is True
    assert planner.kwargs["respawn_delay"] == 0.5
    assert planner.kwargs["respawn_max_retries"] == 4
    assert planner.kwargs["parameters"] == []
    assert (planner.required, planner.exits_before_gone) == (False, 5)
