"""``tmkit render`` as a user runs it, as a real process: from a plan file and its scene,
from a recording written with the project's MCAP writer, and from a recording that the real
scene node, simulation node and recorder made while the scene node grasped and released a
block; bad inputs are one clear error line naming the file (never a traceback) and write
nothing."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from support.bag_runs import log_of, start_recorder, wait_for_exit, wait_for_log
from support.render_recordings import RunSpec, write_run
from support.ros import NodeProcess, start_node
from support.sim_scenes import GANTRY

from tmkit.scene import load_scene

pytestmark = pytest.mark.integration

PLAN = """\
m carriage lift
p 0 0
a PICK-UP block_a table 1 0
m carriage lift
p 0 0
p 0.1 0
p 0.1 -0.39
r block_a grasp
m carriage lift
p 0.1 -0.39
p 0.1 -0.2
p -0.3 -0.2
a PUT-DOWN block_a table -3 0
m carriage lift
p -0.3 -0.2
p -0.3 -0.39
r block_a table
"""
SMALL = ("--size", "160x120", "--max-frames", "20")
WAIT_S = 90.0


def tmkit(*args: str | Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tmkit.cli.main", *map(str, args)],
        check=False,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    directory = tmp_path_factory.mktemp("inputs")
    (directory / "gantry.robray").write_text(GANTRY)
    (directory / "pick.tmp").write_text(PLAN)
    return directory / "pick.tmp", directory / "gantry.robray"


def _one_clear_error(result: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert result.returncode == 1, result.stdout + result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert result.stderr.startswith("tmkit render: error: "), result.stderr
    for needle in needles:
        assert needle in result.stderr, result.stderr


def test_a_plan_and_its_scene(inputs: tuple[Path, Path], tmp_path: Path) -> None:
    plan, scene = inputs
    result = tmkit("render", plan, "--scene", scene, "-o", tmp_path, *SMALL)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    assert "4 key frames" in out
    assert "grasp block_a (grasp)" in out and "PICK-UP block_a table 1 0" in out
    assert "release block_a (table)" in out and "PUT-DOWN block_a table -3 0" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["execution.gif", "key_frames.png"]
    assert "ms per picture" in out and "need a recording" in out


def test_pictures_land_next_to_the_input_by_default(
    inputs: tuple[Path, Path], tmp_path: Path
) -> None:
    plan, scene = inputs
    copy = tmp_path / "pick.tmp"
    copy.write_text(plan.read_text())
    result = tmkit("render", copy, "--scene", scene, "--no-video", *SMALL)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["key_frames.png", "pick.tmp"]


def test_a_recording_gives_the_plots_too(inputs: tuple[Path, Path], tmp_path: Path) -> None:
    _, scene = inputs
    recording = write_run(tmp_path / "run.mcap", load_scene([scene], load_meshes=False))
    out = tmp_path / "out"
    result = tmkit("render", recording, "-o", out, *SMALL)
    assert result.returncode == 0, result.stdout + result.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "execution.gif",
        "key_frames.png",
        "loop_timing.png",
        "tracking_error.png",
    ]
    assert "largest tracking error 2.00 mrad" in result.stdout
    assert "4 overruns" in result.stdout


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (("render", "{dir}/missing.tmp", "--scene", "{scene}"), ("missing.tmp",)),
        (("render", "{dir}/missing.mcap"), ("missing.mcap: no such file",)),
        (("render", "{plan}"), ("no scene files were given",)),
        (
            ("render", "{bad_plan}", "--scene", "{scene}"),
            ("bad.tmp:1:12:", "variable 'elbow'", "carriage, lift"),
        ),
        (("render", "{no_states}"), ("has no /joint_states messages",)),
        (
            ("render", "{plan}", "--scene", "{scene}", "--size", "big"),
            ("size 'big'", "WIDTHxHEIGHT"),
        ),
        (
            ("render", "{plan}", "--scene", "{scene}", "--camera", "side"),
            ("unknown camera 'side'", "fit"),
        ),
        (
            ("render", "{plan}", "--scene", "{scene}", "--plan", "{plan}"),
            ("--plan is for recordings",),
        ),
        (("render", "{plan}", "--scene", "{dir}/nowhere.robray"), ("nowhere.robray",)),
    ],
)
def test_bad_inputs_are_one_clear_error_and_write_nothing(
    inputs: tuple[Path, Path], tmp_path: Path, args: tuple[str, ...], needles: tuple[str, ...]
) -> None:
    plan, scene = inputs
    source = tmp_path / "in"
    source.mkdir()
    bad_plan = source / "bad.tmp"
    bad_plan.write_text(PLAN.replace("m carriage lift\np 0 0\na", "m carriage elbow\np 0 0\na", 1))
    no_states = write_run(
        source / "run.mcap", load_scene([scene], load_meshes=False), RunSpec(joint_states=False)
    )
    names = {
        "dir": source,
        "scene": scene,
        "plan": plan,
        "bad_plan": bad_plan,
        "no_states": no_states,
    }
    out = tmp_path / "out"
    command, *rest = (a.format(**names) for a in args)
    result = tmkit(command, *SMALL, "-o", out, *rest)  # the case's options come last and win
    _one_clear_error(result, *needles)
    assert not out.exists() or list(out.iterdir()) == []


# ------------------------------------------------------------------ a real graph's recording
class Client:
    """Calls the scene node's services from this process."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node("render_test_client", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def reparent(self, frame: str, parent: str) -> None:
        from tmkit_interfaces.srv import ApplyReparent

        client = self.node.create_client(ApplyReparent, "/scene/apply_reparent")
        deadline = time.monotonic() + WAIT_S
        while not client.service_is_ready():
            assert time.monotonic() < deadline, "no /scene/apply_reparent"
            self.executor.spin_once(timeout_sec=0.05)
        future = client.call_async(ApplyReparent.Request(frame=frame, new_parent=parent))
        while not future.done():
            assert time.monotonic() < deadline, "no answer from /scene/apply_reparent"
            self.executor.spin_once(timeout_sec=0.05)
        assert future.result().success, future.result().reason

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


@pytest.fixture
def client(rclpy_context: Any) -> Iterator[Client]:
    c = Client(rclpy_context)
    yield c
    c.close()


def test_a_recording_of_the_real_graph(
    inputs: tuple[Path, Path],
    tmp_path: Path,
    node_env: dict[str, str],
    processes: list[NodeProcess],
    client: Client,
) -> None:
    _, scene = inputs
    scene_node = start_node(
        "tmkit_scene",
        "scene_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"scene_files:=['{scene}']"],
    )
    processes.append(scene_node)
    sim = start_node(
        "tmkit_sim",
        "sim_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"cache_dir:={tmp_path / 'cache'}", "-p", "servo_gains:=['* 4000 60']"],
    )
    processes.append(sim)
    output = tmp_path / "run.mcap"
    recorder = start_recorder(node_env, tmp_path, output, chunk_seconds=0.5)
    processes.append(recorder)
    wait_for_log(sim, "simulation ready", WAIT_S)
    for topic in ("/joint_states", "/sim/object_poses", "/scene/graph", "/scene/reparent"):
        wait_for_log(recorder, f"recording {topic} ", WAIT_S)
    time.sleep(1.0)
    client.reparent("block_a", "grasp")
    time.sleep(1.0)
    client.reparent("block_a", "table")
    time.sleep(1.0)
    assert recorder.stop(timeout=30) == 0, log_of(recorder)
    wait_for_exit(recorder, 30)
    out = tmp_path / "out"
    result = tmkit("render", output, "-o", out, *SMALL, env=dict(os.environ))
    assert result.returncode == 0, result.stdout + result.stderr + log_of(sim)
    assert "grasp block_a (grasp)" in result.stdout
    assert "release block_a (table)" in result.stdout
    assert "4 key frames" in result.stdout
    assert "no /control/state messages" in result.stdout  # no controller in this graph
    assert sorted(p.name for p in out.iterdir()) == ["execution.gif", "key_frames.png"]
