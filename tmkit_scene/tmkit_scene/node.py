"""The scene node: holds the scene graph and publishes it to ROS.

Parameters:
  ``scene_files`` (string array): scene sources in order (URDF, .robray, SRDF, .tmks),
      paths or package:// URIs; a compiled .tmks alone is the fastest start.
  ``package_dirs`` (string array): extra directories for package:// URIs.
  ``root_frame`` (string, default ``world``): the global root's name, the TF root.
  ``publish_rate`` (double, default 30): Hz of /tf for joints and movable objects.
  ``movable_type`` (string, default ``moveable``): geometry of this type makes its frame
      movable (on /tf, since grasps reparent it); reparented frames become movable too.
  ``state_file`` (string, default empty: none): where the scene revision, the frames
      moved since load and the changes of the allowed contacts are kept
      (:mod:`tmkit.scene.state_file`), rewritten atomically on every change and reset
      before it is answered. A node started again in the same launch (the launcher's
      ``TMKIT_LAUNCH_ID``) with the same ``scene_files`` restores it, so a killed and
      restarted scene node keeps its revision, its grasps and their contacts; a new
      launch starts from the loaded scene. A state file that cannot be written at start
      is a clear exit (2); a reparent whose state cannot be written is refused.

Publishes /robot_description (std_msgs/String, transient local), /tf_static (fixed
frames that are not movable, transient local), /tf (joints from /joint_states, and
movable frames), /scene/graph (tmkit_interfaces/SceneGraph, transient local, with its
revision), /scene/reparent (tmkit_interfaces/ReparentEvent) and /scene/markers
(visualization_msgs/MarkerArray, transient local). Serves /scene/get_scene,
/scene/apply_reparent, /scene/change_contacts (the allowed contacts an executed plan
changes: a grasp's finger contacts, so a plan made from the live scene holding an
object does not start "in collision" with the fingers) and /scene/reset. The scene
core does the work; requests it refuses are answered with a reason, never a crash.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from builtin_interfaces.msg import Time
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from tmkit.errors import TmkitError
from tmkit.plan.model import AllowedContacts
from tmkit.scene import SceneGraph
from tmkit.scene.state_file import read_state, restore_scene, scene_state, write_state
from tmkit_interfaces.msg import ReparentEvent
from tmkit_interfaces.msg import SceneGraph as SceneGraphMsg
from tmkit_interfaces.srv import ApplyReparent, ChangeContacts, GetScene, ResetScene
from tmkit_scene.convert import markers_msg, reparent_msg, scene_msg, transforms_msg

EXIT_OK = 0
EXIT_BAD_SCENE = 2
#: The environment variable naming the launch a node runs in (set by ``tmkit launch``).
LAUNCH_ID = "TMKIT_LAUNCH_ID"


class BadParameterError(Exception):
    """A parameter of the node has a value it cannot use."""


LATCHED = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
TF = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
EVENTS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def load(files: list[str], package_dirs: list[str], root: str) -> SceneGraph:
    """The scene of the node's parameters (the core raises SceneError on bad input)."""
    from tmkit.scene.compose import load_scene

    return load_scene(files, root=root, package_dirs=package_dirs, load_meshes=False)


class SceneNode(Node):
    def __init__(self) -> None:
        super().__init__("scene")
        self.declare_parameter("scene_files", [""])
        self.declare_parameter("package_dirs", [""])
        self.declare_parameter("root_frame", "world")
        self.declare_parameter("publish_rate", 30.0)
        self.declare_parameter("movable_type", "moveable")
        self.declare_parameter("state_file", "")
        files = [f for f in self.get_parameter("scene_files").value if f]
        if not files:
            raise BadParameterError("scene_files is empty: give one or more scene sources")
        dirs = [d for d in self.get_parameter("package_dirs").value if d]
        self.root_frame = str(self.get_parameter("root_frame").value)
        rate = float(self.get_parameter("publish_rate").value)
        if not rate > 0.0:
            raise BadParameterError(f"publish_rate is {rate}: it must be above 0 Hz")
        self.movable_type = str(self.get_parameter("movable_type").value)
        self.loaded = load(files, dirs, self.root_frame)
        self.graph = self.loaded
        self.config = self.graph.variables.default()
        self.revision = 1
        self.reparented: set[str] = set()
        self.sources = tuple(files)
        self.session = os.environ.get(LAUNCH_ID, "")
        state_file = str(self.get_parameter("state_file").value)
        self.state_path = Path(state_file) if state_file else None
        if self.state_path is not None:
            self.restore(self.state_path)
        self.dynamic: list[str] = []  # frames on /tf: joints and movable frames
        self.description_pub = self.create_publisher(String, "/robot_description", LATCHED)
        self.static_pub = self.create_publisher(TFMessage, "/tf_static", LATCHED)
        self.tf_pub = self.create_publisher(TFMessage, "/tf", TF)
        self.graph_pub = self.create_publisher(SceneGraphMsg, "/scene/graph", LATCHED)
        self.reparent_pub = self.create_publisher(ReparentEvent, "/scene/reparent", EVENTS)
        self.markers_pub = self.create_publisher(MarkerArray, "/scene/markers", LATCHED)
        self.create_subscription(JointState, "/joint_states", self.on_joint_states, 10)
        self.create_service(GetScene, "/scene/get_scene", self.on_get_scene)
        self.create_service(ApplyReparent, "/scene/apply_reparent", self.on_apply_reparent)
        self.create_service(ChangeContacts, "/scene/change_contacts", self.on_change_contacts)
        self.create_service(ResetScene, "/scene/reset", self.on_reset)
        self.description_pub.publish(String(data=self.graph.metadata.robot_description))
        self.publish_scene()
        self.create_timer(1.0 / rate, self.publish_tf)
        self.get_logger().info(
            f"scene of {len(self.graph)} frames, {len(self.graph.variables)} variables "
            f"from {', '.join(files)}"
        )

    # ------------------------------------------------------------ persistence
    def restore(self, path: Path) -> None:
        """The state of ``path`` when it is this launch's and this scene's; then write
        it (or the fresh state) back, so an unwritable state file shows at once."""
        path.parent.mkdir(parents=True, exist_ok=True)
        state = read_state(path)
        if state is not None and state.session == self.session and state.sources == self.sources:
            self.graph = restore_scene(self.loaded, state, f"the scene state {path}")
            self.revision = state.revision
            self.reparented = {m.frame for m in state.moved}
            self.get_logger().info(
                f"restored scene revision {self.revision} from {path} "
                f"({len(state.moved)} frame(s) moved since load)"
            )
        elif state is not None:
            self.get_logger().info(
                f"the scene state {path} is of another launch or scene: starting from the "
                "loaded scene"
            )
        self.persist(self.graph, self.revision)

    def persist(self, graph: SceneGraph, revision: int) -> None:
        """Write the state of ``graph`` at ``revision`` (SceneError if it cannot be)."""
        if self.state_path is not None:
            state = scene_state(self.loaded, graph, revision, self.sources, self.session)
            write_state(self.state_path, state)

    # ------------------------------------------------------------ publishing
    def stamp(self) -> Time:
        return self.get_clock().now().to_msg()

    def movable(self, name: str) -> bool:
        frame = self.graph[name]
        return frame.joint is None and (name in self.reparented or frame.isa(self.movable_type))

    def publish_scene(self) -> None:
        """The graph, /tf_static and markers (after a load, reparent or reset)."""
        stamp = self.stamp()
        graph = self.graph
        self.dynamic = [n for n in graph.order if graph[n].joint is not None or self.movable(n)]
        static = [n for n in graph.order if graph[n].joint is None and not self.movable(n)]
        self.static_pub.publish(transforms_msg(graph, static, None, stamp, self.root_frame))
        self.graph_pub.publish(scene_msg(graph, self.revision, stamp, self.root_frame))
        self.markers_pub.publish(markers_msg(graph, stamp))
        self.publish_tf()

    def publish_tf(self) -> None:
        if self.dynamic:
            self.tf_pub.publish(
                transforms_msg(self.graph, self.dynamic, self.config, self.stamp(), self.root_frame)
            )

    # ------------------------------------------------------------ inputs
    def on_joint_states(self, msg: JointState) -> None:
        table = self.graph.variables
        values = {
            name: position
            for name, position in zip(msg.name, msg.position, strict=False)
            if name in table  # mimic joints and other robots' joints are not variables
        }
        if values:
            self.config = self.config.with_values(values)

    def on_get_scene(
        self, request: GetScene.Request, response: GetScene.Response
    ) -> GetScene.Response:
        response.scene = scene_msg(self.graph, self.revision, self.stamp(), self.root_frame)
        response.robot_description = self.graph.metadata.robot_description
        return response

    def refuse(self, response: Any, reason: str, log: Callable[[str], Any] | None = None) -> Any:
        """``response`` as a refusal for ``reason`` (logged with ``log``), at this revision."""
        response.success = False
        response.reason = reason
        response.revision = self.revision
        if log is not None:
            log(reason)
        return response

    def stale(self, expected: int) -> str | None:
        """Why a request made at revision ``expected`` (0: any) is stale, if it is."""
        if expected and expected != self.revision:
            return (
                f"stale revision: the scene is at revision {self.revision}, "
                f"the request expected {expected}"
            )
        return None

    def commit(self, graph: SceneGraph, what: str) -> str | None:
        """Persist ``graph`` as the next revision and make it current; why not, if not."""
        try:
            self.persist(graph, self.revision + 1)
        except TmkitError as error:
            return f"{what} not made: {error}"
        self.graph = graph
        self.revision += 1
        return None

    def on_apply_reparent(
        self, request: ApplyReparent.Request, response: ApplyReparent.Response
    ) -> ApplyReparent.Response:
        stale = self.stale(request.expected_revision)
        if stale is not None:
            return self.refuse(response, stale)
        new_parent = request.new_parent or self.graph.root
        try:
            old_parent = self.graph[request.frame].parent
            graph = self.graph.reparent(request.frame, new_parent, self.config)
        except TmkitError as error:
            self.get_logger().warning(f"reparent refused: {error.message}")
            return self.refuse(response, str(error))
        failed = self.commit(graph, "reparent")
        if failed is not None:
            return self.refuse(response, failed, self.get_logger().error)
        self.reparented.add(request.frame)
        stamp = self.stamp()
        self.reparent_pub.publish(
            reparent_msg(graph, request.frame, old_parent, self.revision, stamp, self.root_frame)
        )
        self.publish_scene()
        response.success = True
        response.revision = self.revision
        self.get_logger().info(
            f"reparented {request.frame}: {old_parent} -> {new_parent} (revision {self.revision})"
        )
        return response

    def on_change_contacts(
        self, request: ChangeContacts.Request, response: ChangeContacts.Response
    ) -> ChangeContacts.Response:
        stale = self.stale(request.expected_revision)
        if stale is not None:
            return self.refuse(response, stale)
        try:
            change = AllowedContacts(
                tuple((str(c.frame_a), str(c.frame_b)) for c in request.allow),
                tuple((str(c.frame_a), str(c.frame_b)) for c in request.end),
            )
            graph = self.graph.with_allowed_collisions(
                change.applied_to(self.graph.allowed_collisions)
            )
        except TmkitError as error:
            self.get_logger().warning(f"change of contacts refused: {error.message}")
            return self.refuse(response, str(error))
        if graph is not self.graph:
            failed = self.commit(graph, "change of contacts")
            if failed is not None:
                return self.refuse(response, failed, self.get_logger().error)
            self.graph_pub.publish(scene_msg(graph, self.revision, self.stamp(), self.root_frame))
            shown = [f"+{a}/{b}" for a, b in change.allow] + [f"-{a}/{b}" for a, b in change.end]
            self.get_logger().info(f"allowed contacts {' '.join(shown)} (revision {self.revision})")
        response.success = True
        response.revision = self.revision
        return response

    def on_reset(
        self, request: ResetScene.Request, response: ResetScene.Response
    ) -> ResetScene.Response:
        failed = self.commit(self.loaded, "reset")
        if failed is not None:
            response.success, response.message, response.revision = False, failed, self.revision
            self.get_logger().error(failed)
            return response
        self.reparented.clear()
        self.publish_scene()
        response.success = True
        response.message = f"scene reset to the loaded scene ({len(self.graph)} frames)"
        response.revision = self.revision
        return response


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv)
    node: SceneNode | None = None
    try:
        try:
            node = SceneNode()
        except TmkitError as error:
            rclpy.logging.get_logger("scene").error(f"cannot load the scene:\n{error}")
            return EXIT_BAD_SCENE
        except OSError as error:
            rclpy.logging.get_logger("scene").error(f"cannot use the state file: {error}")
            return EXIT_BAD_SCENE
        except (ParameterException, BadParameterError) as error:
            rclpy.logging.get_logger("scene").error(f"bad parameters: {error}")
            return EXIT_BAD_SCENE
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
