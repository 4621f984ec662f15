"""The scene node as a real process, checked from this process over DDS: every topic
(latched ones by late subscribers), /tf following /joint_states, the services, the
reparent events, changes of the allowed contacts, reset, a compiled scene, and a clear
exit for a bad scene."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from support.ros import REPO_ROOT, NodeProcess, start_node, wait_until

from tmkit.scene.compiled import write_compiled
from tmkit.scene.compose import load_scene

pytestmark = pytest.mark.integration

SCENE = REPO_ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
STARTUP_S = 60.0


def start_scene_node(
    env: dict[str, str],
    log_dir: Path,
    files: list[str | Path],
    rate: float = 50.0,
    name: str = "scene_node",
) -> NodeProcess:
    listed = ", ".join(f"'{f}'" for f in files)
    return start_node(
        "tmkit_scene",
        "scene_node",
        env,
        log_dir,
        ros_args=["-p", f"scene_files:=[{listed}]", "-p", f"publish_rate:={rate}"],
        name=name,
    )


class Probe:
    """A node of the test process that subscribes and calls services."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node("scene_probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received: dict[str, list[Any]] = {}

    def subscribe(self, msg_type: type, topic: str, latched: bool, depth: int = 100) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        qos = QoSProfile(
            depth=depth,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )
        self.received[topic] = []
        self.node.create_subscription(msg_type, topic, self.received[topic].append, qos)

    def spin_until(self, predicate: Callable[[], Any], timeout: float, what: str) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            self.executor.spin_once(timeout_sec=0.05)
            value = predicate()
            if value:
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")

    def call(self, srv_type: type, name: str, request: Any, timeout: float = 20.0) -> Any:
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


@pytest.fixture(scope="module")
def loaded() -> Any:
    return load_scene([SCENE], load_meshes=False)


def transforms_of(messages: list[Any]) -> dict[str, Any]:
    """The latest TransformStamped per child frame in TFMessages."""
    latest: dict[str, Any] = {}
    for message in messages:
        for t in message.transforms:
            latest[t.child_frame_id] = t
    return latest


def test_latched_topics_reach_late_subscribers(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, probe: Probe,
    loaded: Any,
) -> None:  # fmt: skip
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage
    from visualization_msgs.msg import Marker, MarkerArray

    from tmkit_interfaces.msg import SceneGraph

    node = start_scene_node(node_env, tmp_path, [SCENE])
    processes.append(node)
    wait_until(lambda: "scene of 127 frames" in node.log(), STARTUP_S, "the scene node")
    time.sleep(0.5)  # everything is published before anyone subscribes
    probe.subscribe(String, "/robot_description", latched=True)
    probe.subscribe(TFMessage, "/tf_static", latched=True)
    probe.subscribe(SceneGraph, "/scene/graph", latched=True)
    probe.subscribe(MarkerArray, "/scene/markers", latched=True)
    for topic in ("/robot_description", "/tf_static", "/scene/graph", "/scene/markers"):
        probe.spin_until(lambda t=topic: probe.received[t], 20, f"latched {topic}")
    assert probe.received["/robot_description"][0].data == loaded.metadata.robot_description
    graph = probe.received["/scene/graph"][0]
    assert graph.revision == 1 and graph.header.frame_id == "world"
    assert [f.name for f in graph.frames] == list(loaded.names())
    assert len(graph.allowed_collisions) == 397
    assert list(graph.variables) == list(loaded.variables.names)
    static = transforms_of(probe.received["/tf_static"])
    assert static["base"].header.frame_id == "world"
    assert static["right_gripper"].header.frame_id == "right_endpoint"
    assert static["front_table"].header.frame_id == "table_base"
    assert "right_s0" not in static and "block_a" not in static  # a joint, a movable object
    T = np.array(loaded.local_transform("right_arm_mount"))
    assert static["right_arm_mount"].transform.translation.y == pytest.approx(T[1, 3])
    markers = probe.received["/scene/markers"][0].markers
    assert markers[0].action == Marker.DELETEALL
    visual = [g for f in loaded.frames() for g in f.geometry if g.visual]
    assert len(markers) == 1 + len(visual)
    kinds = {m.type for m in markers[1:]}
    assert {Marker.CUBE, Marker.MESH_RESOURCE, Marker.CYLINDER} <= kinds
    block = next(m for m in markers if m.ns == "block_a")
    assert block.header.frame_id == "block_a" and block.frame_locked
    assert block.scale.x == pytest.approx(0.05) and block.color.r == pytest.approx(0.8)
    meshes = [m for m in markers if m.type == Marker.MESH_RESOURCE]
    assert all(m.mesh_resource.startswith("package://example-robot-data/") for m in meshes)


def test_tf_follows_joint_states(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, probe: Probe,
    loaded: Any,
) -> None:  # fmt: skip
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    from tmkit_scene.convert import matrix_of

    node = start_scene_node(node_env, tmp_path, [SCENE], rate=50.0)
    processes.append(node)
    wait_until(lambda: "scene of 127 frames" in node.log(), STARTUP_S, "the scene node")
    probe.subscribe(TFMessage, "/tf", latched=False)
    probe.spin_until(lambda: probe.received["/tf"], 20, "/tf")
    tf = transforms_of(probe.received["/tf"])
    assert {"right_s0", "left_w2", "head_pan", "block_a", "block_f"} <= set(tf)
    assert "right_gripper" not in tf  # fixed: on /tf_static
    assert tf["block_a"].header.frame_id == "front_table"
    expected = loaded.local_transform("right_s0", loaded.variables.configuration({"right_s0": 0.5}))
    states = probe.node.create_publisher(JointState, "/joint_states", 10)
    command = JointState(name=["right_s0", "r_gripper_r_finger_joint", "other_robot_joint"],
                         position=[0.5, 0.01, 3.0])  # fmt: skip

    def turned() -> bool:
        states.publish(command)
        latest = transforms_of(probe.received["/tf"][-5:])
        if "right_s0" not in latest:
            return False
        return bool(np.allclose(matrix_of(latest["right_s0"].transform), expected, atol=1e-9))

    probe.spin_until(turned, 20, "/tf of right_s0 turned by 0.5 rad")
    stamps = [m.transforms[0].header.stamp for m in probe.received["/tf"][-20:]]
    assert len({(s.sec, s.nanosec) for s in stamps}) > 1  # published at the rate, fresh stamps
    assert node.alive()


def test_services_events_and_reset(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, probe: Probe,
    loaded: Any,
) -> None:  # fmt: skip
    from tf2_msgs.msg import TFMessage
    from tmkit_scene.convert import graph_of, matrix_of

    from tmkit_interfaces.msg import AllowedCollision, ReparentEvent, SceneGraph
    from tmkit_interfaces.srv import ApplyReparent, ChangeContacts, GetScene, ResetScene

    node = start_scene_node(node_env, tmp_path, [SCENE])
    processes.append(node)
    wait_until(lambda: "scene of 127 frames" in node.log(), STARTUP_S, "the scene node")
    probe.subscribe(ReparentEvent, "/scene/reparent", latched=False)
    probe.subscribe(SceneGraph, "/scene/graph", latched=True, depth=1)
    probe.subscribe(TFMessage, "/tf", latched=False)
    answer = probe.call(GetScene, "/scene/get_scene", GetScene.Request())
    assert answer.robot_description == loaded.metadata.robot_description
    rebuilt = graph_of(answer.scene)
    assert rebuilt.names() == loaded.names()
    for frame in loaded.frames():
        other = rebuilt[frame.name]
        assert other.parent == frame.parent and other.joint == frame.joint
        assert np.allclose(other.T_parent_frame, frame.T_parent_frame, atol=1e-12)
        assert [g.types for g in other.geometry] == [g.types for g in frame.geometry]
    assert rebuilt.allowed_collisions == loaded.allowed_collisions
    probe.spin_until(lambda: probe.received["/scene/graph"], 20, "the scene graph")

    def reparent(frame: str, parent: str, revision: int = 0) -> Any:
        request = ApplyReparent.Request(frame=frame, new_parent=parent, expected_revision=revision)
        return probe.call(ApplyReparent, "/scene/apply_reparent", request)

    before = loaded.T_world("block_a")
    grasp = reparent("block_a", "end_effector_grasp", revision=1)
    assert grasp.success and grasp.revision == 2 and grasp.reason == ""
    event = probe.spin_until(lambda: probe.received["/scene/reparent"], 20, "a reparent event")[0]
    assert (event.frame, event.old_parent, event.new_parent, event.revision) == (
        "block_a", "front_table", "end_effector_grasp", 2,
    )  # fmt: skip
    T_new = loaded.T_world("end_effector_grasp") @ matrix_of(event.transform)
    assert np.allclose(T_new, before, atol=1e-9)  # the absolute pose is kept
    probe.spin_until(
        lambda: probe.received["/scene/graph"][-1].revision == 2, 20, "revision 2 of the graph"
    )
    moved = next(f for f in probe.received["/scene/graph"][-1].frames if f.name == "block_a")
    assert moved.parent == "end_effector_grasp"
    probe.spin_until(
        lambda: (
            transforms_of(probe.received["/tf"][-3:]).get("block_a")
            and transforms_of(probe.received["/tf"][-3:])["block_a"].header.frame_id
            == "end_effector_grasp"
        ),
        20,
        "/tf of block_a under the gripper",
    )
    for frame, parent, revision, reason in [
        ("blok", "front_table", 0, "unknown frame 'blok'"),
        ("block_a", "tabel", 0, "unknown new parent of 'block_a' 'tabel'"),
        ("end_effector_grasp", "block_a", 0, "would make a cycle"),
        ("right_s0", "world", 0, "only fixed frames can be reparented"),
        ("block_b", "world", 1, "stale revision: the scene is at revision 2"),
    ]:
        refused = reparent(frame, parent, revision)
        assert not refused.success and reason in refused.reason, refused.reason
        assert refused.revision == 2
    assert node.alive()

    def contacts(
        allow: list[tuple[str, str]], end: list[tuple[str, str]], revision: int = 0
    ) -> Any:
        request = ChangeContacts.Request(
            allow=[AllowedCollision(frame_a=a, frame_b=b) for a, b in allow],
            end=[AllowedCollision(frame_a=a, frame_b=b) for a, b in end],
            expected_revision=revision,
        )
        return probe.call(ChangeContacts, "/scene/change_contacts", request)

    finger = "r_gripper_l_finger_tip"
    touch = contacts([(finger, "block_a")], [], revision=2)
    assert touch.success and touch.revision == 3
    scene = probe.call(GetScene, "/scene/get_scene", GetScene.Request()).scene
    assert graph_of(scene).is_allowed("block_a", finger) and scene.revision == 3
    assert contacts([("block_a", finger)], []).revision == 3  # already allowed: no change
    for allow, end, revision, reason in [
        ([("block_a", "ghost")], [], 0, "unknown frame 'ghost'"),
        ([("block_a", "block_b")], [("block_b", "block_a")], 0, "both allowed and ended"),
        ([], [("block_a", finger)], 2, "stale revision: the scene is at revision 3"),
    ]:
        refused = contacts(allow, end, revision)
        assert not refused.success and reason in refused.reason, refused.reason
        assert refused.revision == 3
    assert node.alive()
    reset = probe.call(ResetScene, "/scene/reset", ResetScene.Request())
    assert reset.success and reset.revision == 4
    after = probe.call(GetScene, "/scene/get_scene", GetScene.Request()).scene
    assert after.revision == 4
    assert next(f for f in after.frames if f.name == "block_a").parent == "front_table"
    assert graph_of(after).allowed_collisions == loaded.allowed_collisions
    assert len(probe.received["/scene/reparent"]) == 1  # refusals publish no event


def test_a_compiled_scene_and_a_bad_scene(
    node_env: dict[str, str], processes: list[NodeProcess], tmp_path: Path, probe: Probe,
    loaded: Any,
) -> None:  # fmt: skip
    from tmkit_interfaces.srv import GetScene

    compiled = tmp_path / "scene.tmks"
    write_compiled(load_scene([SCENE]), compiled)
    node = start_scene_node(node_env, tmp_path, [compiled])
    processes.append(node)
    wait_until(lambda: "scene of 127 frames" in node.log(), STARTUP_S, "the node on a .tmks")
    answer = probe.call(GetScene, "/scene/get_scene", GetScene.Request())
    assert [f.name for f in answer.scene.frames] == list(loaded.names())
    assert answer.robot_description == loaded.metadata.robot_description
    bad = tmp_path / "bad.robray"
    bad.write_text("frame a { parent nowhere; }\n")
    failed = start_scene_node(node_env, tmp_path, [bad], name="bad_scene_node")
    processes.append(failed)
    wait_until(lambda: not failed.alive(), STARTUP_S, "the node on a bad scene to exit")
    assert failed.popen.returncode == 2
    log = failed.log()
    assert "bad.robray:1:18: unknown parent frame 'nowhere'" in log
    assert "Traceback" not in log
