"""The simulation node as a real process, checked over DDS from this process:
/joint_states at 1 kHz of simulated time and their content, /clock, /sim/status, the
object poses, lockstep stepping, commands (and bad ones), rendering, reset, a grasp
and a release driven by the real scene node's reparent events, and clear exits for
bad parameters."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.ros import REPO_ROOT, NodeProcess, start_node, wait_until

from tmkit.scene import SceneGraph
from tmkit.scene.compose import load_scene

pytestmark = pytest.mark.integration

SCENE = REPO_ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
STARTUP_S = 90.0
READY = "simulation ready"
#: How long to wait for a message or a log line (the machine is shared: be patient).
WAIT_S = 60.0


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sim-cache")


@pytest.fixture(scope="module")
def graph() -> SceneGraph:
    return load_scene([SCENE], load_meshes=False)


def start_sim(
    env: dict[str, str], log_dir: Path, cache: Path, *params: str, files: bool = True
) -> NodeProcess:
    ros_args = ["-p", f"cache_dir:={cache}"]
    if files:
        ros_args += ["-p", f"scene_files:=['{SCENE}']"]
    for p in params:
        ros_args += ["-p", p]
    return start_node("tmkit_sim", "sim_node", env, log_dir, ros_args=ros_args)


class Probe:
    """A node of the test process that subscribes, publishes and calls services."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node("sim_probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received: dict[str, list[Any]] = {}

    def subscribe(self, msg_type: type, topic: str, depth: int = 1000) -> list[Any]:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.received[topic] = []
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(msg_type, topic, self.received[topic].append, qos)
        return self.received[topic]

    def spin_until(self, predicate: Callable[[], Any], timeout: float, what: str) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            self.executor.spin_once(timeout_sec=0.01)
            value = predicate()
            if value:
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def call(self, srv_type: type, name: str, request: Any, timeout: float = 60.0) -> Any:
        client = self.node.create_client(srv_type, name)
        self.spin_until(client.service_is_ready, timeout, f"service {name}")
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f"the answer of {name}")
        self.node.destroy_client(client)
        return future.result()

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


@pytest.fixture
def probe(rclpy_context: Any) -> Iterator[Probe]:
    p = Probe(rclpy_context)
    yield p
    p.close()


def ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def step(probe: Probe, steps: int) -> Any:
    from tmkit_interfaces.srv import StepSimulation

    response = probe.call(StepSimulation, "/sim/step", StepSimulation.Request(steps=steps))
    assert response.success, response.message
    return response


def test_paced_streams(
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    probe: Probe,
    cache: Path,
    graph: SceneGraph,
) -> None:
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage

    from tmkit_interfaces.msg import SimulationStatus

    states = probe.subscribe(JointState, "/joint_states")
    clocks = probe.subscribe(Clock, "/clock")
    poses = probe.subscribe(TFMessage, "/sim/object_poses", depth=100)
    status = probe.subscribe(SimulationStatus, "/sim/status", depth=100)
    node = start_sim(node_env, tmp_path, cache)
    processes.append(node)
    wait_until(lambda: READY in node.log(), STARTUP_S, "the simulation node")
    probe.spin_until(lambda: len(states) > 200, 30, "joint states")
    states.clear()
    began = time.monotonic()
    probe.spin_for(2.0)
    elapsed = time.monotonic() - began
    # 1 kHz of simulated time: consecutive stamps 1 ms apart, about 1000 a wall second
    stamps = np.array([ns(m.header.stamp) for m in states])
    assert len(stamps) > 500 * elapsed
    gaps = np.diff(stamps)
    assert np.median(gaps) == 1_000_000 and gaps.min() > 0
    first = states[0]
    joints = [f.name for f in graph.frames() if f.joint is not None]
    assert list(first.name) == joints and len(joints) == 19
    assert len(first.position) == len(first.velocity) == len(first.effort) == 19
    np.testing.assert_allclose(first.position, 0.0, atol=1e-3)  # holding the start
    s1 = joints.index("right_s1")
    assert first.effort[s1] == pytest.approx(-56.4, abs=1.0)  # holding the arm up at q = 0
    clock_stamps = [ns(c.clock) for c in clocks]
    assert len(clock_stamps) > 500 and clock_stamps == sorted(clock_stamps)
    latest = poses[-1]
    assert [t.child_frame_id for t in latest.transforms] == [f"block_{c}" for c in "abcdef"]
    block = latest.transforms[0]
    assert block.header.frame_id == "world"
    expected = graph.T_world("block_a")[:3, 3]
    got = (
        block.transform.translation.x,
        block.transform.translation.y,
        block.transform.translation.z,
    )
    np.testing.assert_allclose(got, expected, atol=1e-3)
    probe.spin_until(lambda: len(status) > 5, WAIT_S, "status")
    last = status[-1]
    assert not last.lockstep and last.timestep == pytest.approx(0.001)
    assert 0.5 < last.real_time_factor < 1.2 and last.steps > 1000
    assert node.alive()
    assert node.stop() == 0  # SIGINT: a clean stop, nothing published into a dead context
    assert "ERROR" not in node.log_path.read_text()


def test_lockstep_commands_render_and_reset(
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    probe: Probe,
    cache: Path,
) -> None:
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    from tmkit_interfaces.srv import RenderImage

    states = probe.subscribe(JointState, "/joint_states")
    commands = probe.node.create_publisher(JointState, "/joint_commands", 10)
    node = start_sim(node_env, tmp_path, cache, "mode:=lockstep")
    processes.append(node)
    wait_until(lambda: READY in node.log(), STARTUP_S, "the simulation node")
    assert "mode lockstep" in node.log()
    time.sleep(0.5)
    probe.spin_for(0.3)
    assert len(states) <= 1  # it does not run on its own
    response = step(probe, 100)
    assert ns(response.sim_time) == 100_000_000
    probe.spin_until(
        lambda: states and ns(states[-1].header.stamp) == 100_000_000, WAIT_S, "step 100"
    )
    index = list(states[-1].name).index("right_s0")

    def command(names: list[str], positions: list[float]) -> None:
        wait_until(lambda: commands.get_subscription_count() > 0, WAIT_S, "the command subscriber")
        commands.publish(JointState(name=names, position=positions))
        probe.spin_for(0.2)

    command(["right_s0", "left_tentacle"], [0.3, 1.0])
    step(probe, 1500)
    probe.spin_until(lambda: ns(states[-1].header.stamp) == 1_600_000_000, WAIT_S, "step 1600")
    assert states[-1].position[index] == pytest.approx(0.3, abs=2e-3)
    wait_until(lambda: "left_tentacle" in node.log(), WAIT_S, "the unknown-joint warning")
    command(["right_s0"], [float("nan")])
    command(["right_s0", "right_s1"], [0.1])
    step(probe, 200)
    probe.spin_until(lambda: ns(states[-1].header.stamp) == 1_800_000_000, WAIT_S, "step 1800")
    assert states[-1].position[index] == pytest.approx(0.3, abs=2e-3)  # refused: still held
    log = node.log()
    assert "not finite: right_s0=nan" in log and "gives 1 positions" in log
    image = probe.call(RenderImage, "/sim/render", RenderImage.Request(width=320, height=240))
    assert image.success, image.message
    assert (image.image.width, image.image.height, image.image.encoding) == (320, 240, "rgb8")
    assert len(image.image.data) == 320 * 240 * 3
    pixels = np.frombuffer(bytes(image.image.data), dtype=np.uint8)
    assert pixels.std() > 10
    bad = probe.call(RenderImage, "/sim/render", RenderImage.Request(camera="ceiling"))
    assert not bad.success and "unknown camera 'ceiling'" in bad.message
    reset = probe.call(Trigger, "/sim/reset", Trigger.Request())
    assert reset.success
    probe.spin_until(lambda: abs(states[-1].position[index]) < 1e-9, WAIT_S, "the reset state")
    assert ns(states[-1].header.stamp) == 1_800_000_000  # time goes on, physics restarts
    step(probe, 500)
    probe.spin_until(lambda: ns(states[-1].header.stamp) == 2_300_000_000, WAIT_S, "step 2300")
    assert abs(states[-1].position[index]) < 1e-3  # the old command was dropped
    assert node.alive()


def test_grasp_and_release_follow_the_scene_node(
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    probe: Probe,
    cache: Path,
    graph: SceneGraph,
) -> None:
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage

    from tmkit_interfaces.srv import ApplyReparent

    scene = start_node(
        "tmkit_scene",
        "scene_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"scene_files:=['{SCENE}']"],
    )
    processes.append(scene)
    states = probe.subscribe(JointState, "/joint_states")
    poses = probe.subscribe(TFMessage, "/sim/object_poses", depth=100)
    commands = probe.node.create_publisher(JointState, "/joint_commands", 10)
    # no scene_files: the model comes from /scene/get_scene (and the URDF text in it)
    node = start_sim(node_env, tmp_path, cache, "mode:=lockstep", files=False)
    processes.append(node)
    wait_until(lambda: READY in node.log(), STARTUP_S, "the simulation node")
    step(probe, 10)

    def block_and_gripper() -> tuple[np.ndarray, np.ndarray]:
        probe.spin_until(lambda: poses and states, WAIT_S, "state")
        state, tf = states[-1], poses[-1]
        q = graph.variables.configuration(
            {n: p for n, p in zip(state.name, state.position, strict=True) if n in graph.variables}
        )
        t = tf.transforms[0].transform.translation
        return np.array([t.x, t.y, t.z]), graph.T_world("end_effector_grasp", q)

    def reparent(frame: str, parent: str) -> None:
        answer = probe.call(
            ApplyReparent,
            "/scene/apply_reparent",
            ApplyReparent.Request(frame=frame, new_parent=parent),
        )
        assert answer.success, answer.reason

    start_block, _ = block_and_gripper()
    reparent("block_a", "end_effector_grasp")
    wait_until(lambda: "grasped block_a with right_w2" in node.log(), WAIT_S, "the grasp")
    step(probe, 10)
    probe.spin_for(0.2)
    block, T_gripper = block_and_gripper()
    held = np.linalg.inv(T_gripper) @ np.append(block, 1.0)
    wait_until(lambda: commands.get_subscription_count() > 0, WAIT_S, "the command subscriber")
    for k in range(1, 11):  # raise and turn the shoulder: the block goes up with the arm
        commands.publish(JointState(name=["right_s0", "right_s1"], position=[0.03 * k, -0.03 * k]))
        probe.spin_for(0.05)
        step(probe, 100)
    step(probe, 500)
    probe.spin_for(0.3)
    block, T_gripper = block_and_gripper()
    assert block[2] - start_block[2] > 0.1  # it was lifted...
    following = np.linalg.inv(T_gripper) @ np.append(block, 1.0)
    assert np.linalg.norm(following[:3] - held[:3]) < 1e-3  # ...held where it was grasped
    reparent("block_a", "front_table")
    wait_until(lambda: "released block_a" in node.log(), WAIT_S, "the release")
    lifted = block.copy()
    step(probe, 1500)
    probe.spin_for(0.3)
    fallen, _ = block_and_gripper()
    assert fallen[2] < lifted[2] - 0.05  # let go: it falls
    assert node.alive() and scene.alive()


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (["mode:=warp"], "parameter mode is 'warp'"),
        (["object_offsets.block_z:=[0.1, 0.0, 0.0]"], "names 'block_z'"),
        (["servo_gains:=['* 10']"], "servo_gains[0]"),
        (["lockstp:=true"], "unknown parameter 'lockstp'"),
    ],
)
def test_bad_parameters_exit_with_a_clear_message(
    node_env: dict[str, str],
    processes: list[NodeProcess],
    tmp_path: Path,
    cache: Path,
    params: list[str],
    message: str,
) -> None:
    node = start_sim(node_env, tmp_path, cache, *params)
    processes.append(node)
    assert node.popen.wait(timeout=STARTUP_S) == 2
    log = node.log()
    assert "cannot start the simulation" in log and message in log
    assert "Traceback" not in log


def test_no_scene_node_is_a_clear_exit(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, cache: Path
) -> None:
    node = start_sim(node_env, tmp_path, cache, "scene_timeout:=1.0", files=False)
    processes.append(node)
    assert node.popen.wait(timeout=STARTUP_S) == 2
    log = node.log()
    assert "no scene node answered /scene/get_scene within 1 s" in log
    assert "Traceback" not in log


def test_a_missing_mesh_is_a_clear_exit(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, cache: Path
) -> None:
    scene = tmp_path / "broken.robray"
    scene.write_text(
        'frame widget { translation [0, 0, 1]; geometry { mesh "widget.stl"; isa moveable; } }\n'
    )
    node = start_node(
        "tmkit_sim",
        "sim_node",
        node_env,
        tmp_path,
        ros_args=["-p", f"scene_files:=['{scene}']", "-p", f"cache_dir:={cache}"],
    )
    processes.append(node)
    assert node.popen.wait(timeout=STARTUP_S) == 2
    log = node.log()
    assert "cannot start the simulation" in log and "mesh file not found" in log
    assert "widget.stl" in log and "broken.robray:1:" in log
    assert "Traceback" not in log
