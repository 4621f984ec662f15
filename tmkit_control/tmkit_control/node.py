"""The control node: the 1 kHz trajectory-tracking loop with its QP correction layer,
serving plan execution (/control/execute) and FollowJointTrajectory
(/control/follow_joint_trajectory).

The loop runs in a process of its own (:mod:`tmkit_control.loop_process`: on its only
thread, SCHED_FIFO where permitted, nothing there waits for this process's interpreter
lock); this process does the ROS side: the 1 kHz traffic on a node of its own
(``control_io``, an events executor on one thread: joint states into shared memory, a
publisher thread for the commands), and the actions, services and reports on this one
(a multithreaded executor).

Parameters (see config/control_node.yaml): ``rate`` (Hz), ``scene_files`` (empty:
the scene node's /scene/get_scene), ``package_dirs``, ``joints`` (empty: every
variable of the scene), ``end_effectors``, ``gripper_joints``, ``gripper_open``,
``gripper_closed``, ``gripper_speed``, ``acceleration_limit`` or
``acceleration_time``, ``velocity_scale``, ``state_timeout`` (a pause),
``lost_timeout`` (a failure), ``pause_time``, the default tolerances, the workspace
term's gain and weights,
the grasp checks, ``busy_wait``, ``realtime_priority``, ``loop_cpu``, ``cpu_latency``,
``state_rate``, ``statistics_period``, ``object_poses_topic``.

Topics: subscribes /joint_states and the object poses; publishes /joint_commands
(sensor_msgs/JointState: position, velocity as feedforward) every tick from a
publisher thread, /control/state (ControllerState) at ``state_rate`` and
/control/statistics (LoopStatistics) every ``statistics_period``. Clients:
/scene/get_scene, /scene/apply_reparent.
"""

from __future__ import annotations

import gc
import itertools
import signal
import sys
import threading
import time

import numpy as np
import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from tmkit.control.arm import ArmKinematics
from tmkit.control.controller import ControllerSettings, LoopStatus, SegmentState
from tmkit.control.errors import ControlError
from tmkit.control.grippers import GripperSet
from tmkit.control.joints import JointSet
from tmkit.control.qp import QPSettings
from tmkit.control.tracker import TrackerSettings
from tmkit.errors import TmkitError
from tmkit.scene.graph import SceneGraph
from tmkit.scene.kinematics import KinematicModel
from tmkit_control.cdr import JointStateBytes
from tmkit_control.command_output import CommandPublisher
from tmkit_control.convert import point_msg, statistics_msg
from tmkit_control.goals import GoalSlot
from tmkit_control.loop_client import CommandView, LoopClient
from tmkit_control.loop_process import LoopConfig
from tmkit_control.objects import ObjectPoses
from tmkit_control.parameters import ControlParameters, declare_and_read
from tmkit_control.scene_link import SceneLink, grippers_of
from tmkit_control.state_input import JointStateInput
from tmkit_interfaces.msg import ControllerState
from tmkit_interfaces.msg import LoopStatistics as LoopStatisticsMsg
from tmkit_interfaces.srv import ApplyReparent, ChangeContacts, GetScene

EXIT_OK = 0
EXIT_BAD_PARAMETERS = 2
EXIT_FAILED = 1

SENSOR = QoSProfile(
    depth=5, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.BEST_EFFORT
)
COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
STATE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class ControlNode(Node):
    def __init__(self) -> None:
        super().__init__("control")
        self.params: ControlParameters = declare_and_read(self)
        p = self.params
        self.actions = ReentrantCallbackGroup()
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        # The 1 kHz traffic has its own node, spun by an events executor on its own
        # thread (far less interpreter time per message than the waitset executors);
        # the actions, whose callbacks block for a goal's duration, stay on this one.
        self.io = rclpy.create_node(
            "control_io",
            context=self.context,
            parameter_overrides=[Parameter("use_sim_time", value=self.sim_time)],
        )
        # One /clock subscription is enough (each costs interpreter time at 1 kHz): the
        # io node's. Everything here tells time by ``ros_clock``.
        self.ros_clock = self.io.get_clock()
        if self.sim_time:
            self.set_parameters([Parameter("use_sim_time", value=False)])
        self.get_scene = self.create_client(
            GetScene, "/scene/get_scene", callback_group=self.actions
        )
        self.apply_reparent = self.create_client(
            ApplyReparent, "/scene/apply_reparent", callback_group=self.actions
        )
        self.change_contacts = self.create_client(
            ChangeContacts, "/scene/change_contacts", callback_group=self.actions
        )
        self.scene_link = SceneLink(self, self.get_scene)
        self.graph = self.scene_link.load(p)
        self.joints = JointSet.from_graph(
            self.graph,
            acceleration=p.acceleration_limit or None,
            acceleration_time=p.acceleration_time,
            velocity_scale=p.velocity_scale,
            names=p.joints or None,
        )
        self.grippers = GripperSet(grippers_of(p, self.graph), self.graph)
        end_effectors = tuple(g.end_effector for g in self.grippers.grippers)
        period = 1.0 / p.rate
        ring = int(max(p.statistics_period, 1.0) / period * 4) + 1024
        # The loop runs in a process of its own: nothing there waits for this
        # process's interpreter lock (callbacks, publishing, actions).
        self.loop = LoopClient(
            LoopConfig.of(
                self.graph,
                joints=self.joints,
                end_effectors=end_effectors,
                tracker=TrackerSettings(
                    workspace_gain=p.workspace_gain,
                    position_weight=p.position_weight,
                    orientation_weight=p.orientation_weight,
                    qp=QPSettings(regularization=p.regularization),
                ),
                controller=ControllerSettings(
                    state_timeout=p.state_timeout,
                    lost_timeout=p.lost_timeout,
                    pause_time=p.pause_time,
                ),
                period=period,
                sim_time=self.sim_time,
                busy_wait=p.busy_wait,
                priority=p.realtime_priority,
                ring=ring,
                cpu=p.loop_cpu,
                cpu_latency=p.cpu_latency,
            )
        )
        # Which joints move each end effector (for choosing the QP of a trajectory).
        self.arm_indices = [
            {int(i) for i in ArmKinematics(self.graph, self.joints, tip).indices}
            for tip in end_effectors
        ]
        self.kinematics = KinematicModel(self.graph)
        self._scene_indices = np.array(
            [
                self.joints.index_of(n) if n in self.joints else -1
                for n in self.graph.variables.names
            ]
        )
        self._scene_defaults = self.graph.variables.default().vector.copy()
        n = len(self.joints)
        self.state = JointStateInput(self.joints.names)
        self.objects = ObjectPoses(self.graph.root)
        self.slot = GoalSlot()
        self._tags = itertools.count(1)
        self._tag_lock = threading.Lock()
        self._q, self._v = np.zeros(n), np.zeros(n)  # the callback's copy for the loop
        self._qp_failures = 0
        self.command_view = CommandView(n)
        io = self.io
        self.command_pub = io.create_publisher(JointState, "/joint_commands", COMMANDS)
        self._command_bytes = JointStateBytes(self.joints.names)
        self.output = CommandPublisher(
            n, self.loop.wait_command, self.loop.read_command, self._publish_command
        )
        self.state_pub = io.create_publisher(ControllerState, "/control/state", STATE)
        self.statistics_pub = io.create_publisher(LoopStatisticsMsg, "/control/statistics", STATE)
        io.create_subscription(JointState, "/joint_states", self._on_joint_state, SENSOR)
        io.create_subscription(TFMessage, p.object_poses_topic, self._on_objects, SENSOR)
        io.create_timer(1.0 / p.state_rate, self._publish_state)
        io.create_timer(p.statistics_period, self._publish_statistics)
        if self.sim_time:  # the loop tells lost states by the simulation clock
            io.create_timer(0.005, lambda: self.loop.set_clock(self._ros_seconds()))
        from tmkit_control.execute_action import ExecuteServer
        from tmkit_control.follow_action import FollowServer

        self.execute_server = ExecuteServer(self)
        self.follow_server = FollowServer(self)

    # ------------------------------------------------------------ setup
    def fetch_scene(self, timeout: float) -> SceneGraph | None:
        return self.scene_link.fetch(timeout, spin=not self.spinning)

    spinning = False  # set once the executors spin this node

    def current_scene(self) -> SceneGraph:
        """The scene now: the scene node's when it answers (unless the scene came from
        files), else the node's own copy kept through confirmed reparents."""
        if not self.params.scene_files:
            graph = self.fetch_scene(2.0)
            if graph is not None:
                self.graph = graph
        return self.graph

    def note_reparent(self, frame: str, new_parent: str) -> None:
        """Keep the own copy of the scene through a reparent the scene node confirmed."""
        q, _ = self.measured()
        config = self.graph.variables.configuration(self.scene_vector(q))
        try:
            self.graph = self.graph.reparent(frame, new_parent or self.graph.root, config)
        except TmkitError as error:
            self.get_logger().warning(f"own scene copy not reparented: {error.message}")

    def start(self) -> None:
        if not self.loop.wait_running(60.0):
            raise ControlError(f"the control loop's process did not start:\n{self.loop.failure}")
        self.get_logger().info(
            f"controlling {len(self.joints)} joints at {self.params.rate:g} Hz "
            f"({'sim time, driven by joint states' if self.sim_time else 'wall clock'}); "
            f"loop process: {self.loop.scheduling}; end effectors "
            f"{', '.join(g.end_effector for g in self.grippers.grippers)}"
        )

    def close(self) -> None:
        self.output.close()
        self.loop.close()
        self.io.destroy_node()

    def now(self) -> float:
        """The time goals run on, s: the ROS clock on sim time, else the monotonic clock."""
        if self.sim_time:
            return self._ros_seconds()
        return time.monotonic()

    def _ros_seconds(self) -> float:
        return self.ros_clock.now().nanoseconds * 1e-9

    def next_tags(self, count: int) -> int:
        """The first of ``count`` fresh segment tags."""
        with self._tag_lock:
            first = next(self._tags)
            for _ in range(count - 1):
                next(self._tags)
            return first

    def _publish_command(self, positions: np.ndarray, velocities: np.ndarray, _seq: int) -> None:
        sec, nanosec = divmod(self.ros_clock.now().nanoseconds, 1_000_000_000)
        self.command_pub.publish(self._command_bytes.message(sec, nanosec, positions, velocities))

    # ------------------------------------------------------------ inputs
    def _on_joint_state(self, msg: JointState) -> None:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        state = self.state
        state.on_message(msg.name, msg.position, msg.velocity, stamp)
        arrival = state.read(self._q, self._v)
        if self.sim_time:
            self.loop.set_clock(self._ros_seconds())
        self.loop.write_state(self._q, self._v, state.stamp, arrival, state.complete, state.count)

    def _on_objects(self, msg: TFMessage) -> None:
        self.objects.update(msg.transforms)

    # ------------------------------------------------------------ measured values
    def measured(self) -> tuple[np.ndarray, np.ndarray]:
        q, v = np.zeros(len(self.joints)), np.zeros(len(self.joints))
        self.state.read(q, v)
        return q, v

    def scene_vector(self, q: np.ndarray) -> np.ndarray:
        """A full scene configuration from joint-set values (others at their default)."""
        idx = self._scene_indices
        return np.where(idx >= 0, q[np.maximum(idx, 0)], self._scene_defaults)

    # ------------------------------------------------------------ state out
    def _publish_state(self) -> None:
        """ControllerState: ``reference`` is where the controller wanted the joints at its
        last tick (the interpolated reference with the correction's offset: what the
        tolerances check), ``feedback`` what it measured then, ``error`` their
        difference, ``output`` the command it sent."""
        self.loop.poll_messages()
        if not self.loop.initialized:
            return
        command = self.command_view
        status = self.loop.status(command)
        _, velocities = self.measured()
        msg = ControllerState()
        msg.header.stamp = self.ros_clock.now().to_msg()
        msg.joint_names = list(self.joints.names)
        msg.reference = point_msg(status.desired)
        msg.feedback = point_msg(status.measured, velocities)
        msg.error = point_msg(status.desired - status.measured)
        msg.output = point_msg(command.positions, command.velocities)
        msg.workspace_error = float(command.workspace_error_norm)
        msg.holding = status.state is not SegmentState.RUNNING
        msg.fault = self.fault_text(status)
        self.state_pub.publish(msg)
        if command.qp_failures > self._qp_failures:
            self.get_logger().warning(
                f"the correction QP did not solve {command.qp_failures - self._qp_failures} "
                "times (projected gradient answered instead)"
            )
            self._qp_failures = command.qp_failures

    def fault_text(self, status: LoopStatus | None = None) -> str:
        if self.loop.failure:
            return f"control loop stopped: {self.loop.failure.splitlines()[-1]}"
        status = status or self.loop.status()
        if status.fault:
            return (
                f"joint states stale (none for more than {self.params.state_timeout * 1000:.0f} ms;"
                f" {status.fault_age * 1000:.1f} ms now): "
                + ("the motion failed; holding" if status.lost else "the motion pauses")
            )
        if status.stopping:
            return "stopping"
        return ""

    def _publish_statistics(self) -> None:
        summary = self.loop.statistics()
        gap = self.state.take_gap()
        if gap > 0.5 * self.params.state_timeout:
            self.get_logger().warning(
                f"joint states came up to {gap * 1000:.1f} ms apart in the last "
                f"{summary.window:.1f} s (a stalled publisher, or this process busy)"
            )
        self.statistics_pub.publish(
            statistics_msg(summary, self.ros_clock.now().to_msg(), self.loop.scheduling)
        )


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stopping = [False]

    def on_signal(_signum: int, _frame: object) -> None:
        stopping[0] = True  # only a flag: the main thread notices it

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node: ControlNode | None = None
    try:
        try:
            node = ControlNode()
        except (TmkitError, ValueError) as error:
            rclpy.logging.get_logger("control").error(f"cannot start:\n{error}")
            return EXIT_BAD_PARAMETERS
        actions = MultiThreadedExecutor(num_threads=3, context=node.context)
        actions.add_node(node)
        io = EventsExecutor(context=node.context)
        io.add_node(node.io)
        node.spinning = True
        # A short switch interval lets the loop thread take the interpreter lock
        # promptly from the other threads; frozen startup objects keep collections short.
        sys.setswitchinterval(node.params.switch_interval)
        gc.collect()
        gc.freeze()
        node.start()
        stop = threading.Event()
        spinners = [
            threading.Thread(target=_spin, args=(e, stop), name=name, daemon=True)
            for e, name in ((io, "io-executor"), (actions, "action-executor"))
        ]
        for spinner in spinners:
            spinner.start()
        while not stopping[0] and all(s.is_alive() for s in spinners):
            node.loop.poll_messages()
            if node.loop.failure or not node.loop.alive():
                node.get_logger().error(f"the control loop failed:\n{node.loop.failure}")
                return EXIT_FAILED
            time.sleep(0.02)
        stop.set()
        for spinner in spinners:
            spinner.join(1.0)
        return EXIT_OK
    except (KeyboardInterrupt, ExternalShutdownException):
        return EXIT_OK
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()


def _spin(executor: object, stop: threading.Event) -> None:
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)  # type: ignore[attr-defined]
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == "__main__":
    sys.exit(main())
