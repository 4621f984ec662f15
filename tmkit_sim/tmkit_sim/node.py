"""The simulation node: a MuJoCo simulation of the scene standing in for the robot.

The scene comes from the scene node (``/scene/get_scene``: frames, geometry, mesh URIs
and the robot's URDF text, whose link inertia the model takes), or, when the parameter
``scene_files`` is set, from the same files the scene node reads (so it can run alone).
Parameters are documented in ``config/sim_node.yaml``.

Topics published:
  ``/joint_states`` (sensor_msgs/JointState; every robot joint by URDF name; positions rad
      or m, velocities rad/s or m/s, efforts N·m or N: the servo force plus the gravity
      compensation) at ``joint_state_rate`` Hz of simulated time (1 kHz: every step);
  ``/clock`` (rosgraph_msgs/Clock) at ``clock_rate`` Hz of simulated time, for nodes on
      ``use_sim_time``; it never runs backwards (a reset restarts the physics, not time);
      every stamp the node publishes (but the status's) is this simulated time;
  ``/sim/object_poses`` (tf2_msgs/TFMessage; the true pose of each movable object,
      frame_id the root frame) at ``object_pose_rate`` Hz of simulated time;
  ``/sim/status`` (tmkit_interfaces/SimulationStatus; real-time factor, mode, steps) at
      ``status_rate`` Hz of wall time.

Commands: ``/joint_commands`` (sensor_msgs/JointState; reliable, depth 10: a command
may name only some joints, e.g. an arm's or a gripper's, so none is dropped): ``name`` and
``position`` (rad or m), optionally ``velocity`` (rad/s or m/s, fed forward to the
servos). Names are URDF joint names or scene variables; the Baxter's grippers are
commanded by ``l_gripper_l_finger_joint`` and ``r_gripper_l_finger_joint`` (each finger
has its own servo; the mimic fingers follow). Joints not named hold their last target;
until the first command the robot holds the scene's start configuration. Unknown names
are ignored with a throttled warning naming them; a command with non-finite values or
mismatched lengths is refused whole with a throttled error.

Grasps: a ``/scene/reparent`` event (and every ``/scene/graph`` revision) that puts a
movable object under a frame on the robot's moving links welds the object to that link
at their current relative pose; putting it under any other frame releases it.

Services: ``/sim/reset`` (std_srvs/Trigger): back to the start state; ``/sim/step``
(tmkit_interfaces/StepSimulation): advance N steps, lockstep mode only; ``/sim/render``
(tmkit_interfaces/RenderImage): an rgb8 image from the overview camera (or another).

Modes (parameter ``mode``): ``paced`` (default) follows the wall clock at
``real_time_factor``; ``lockstep`` advances only on ``/sim/step``. With
``lockstep_command_timeout`` > 0, each lockstep step first waits (up to that many wall
seconds) for a command that arrived after the last published joint state: a controller
that answers every state then runs in deterministic lockstep with the simulation. In
paced mode, ``command_sync_timeout`` > 0 does the same while a controller is answering:
each step waits (up to that long) for the command answering the last state, so a
controller the machine delays holds the simulation back (its real-time factor drops)
instead of falling behind the robot; a controller that stops answering is waited for
once, then the simulation runs free until commands come again.
"""

from __future__ import annotations

import array
import functools
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import (
    ExternalShutdownException,
    MultiThreadedExecutor,
    SingleThreadedExecutor,
)
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from tmkit.errors import TmkitError
from tmkit.sim.commands import CommandError
from tmkit.sim.pacing import RateMeter
from tmkit_interfaces.msg import ReparentEvent, SimulationStatus
from tmkit_interfaces.msg import SceneGraph as SceneGraphMsg
from tmkit_interfaces.srv import RenderImage, StepSimulation
from tmkit_sim.convert import RosOutputs, image_msg, time_msg
from tmkit_sim.params import DEFAULTS, NodeSettings, settings_of
from tmkit_sim.rendering import RenderWorker
from tmkit_sim.runner import Rates, SimRunner
from tmkit_sim.scene_source import build_simulation

EXIT_OK = 0
EXIT_BAD_START = 2

LATCHED = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
STREAM = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
EVENTS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
WARN_EVERY_S = 5.0

Callback = TypeVar("Callback", bound=Callable[..., Any])


def guarded(callback: Callback) -> Callback:
    """A callback that logs an unexpected error instead of ending the node's executor."""

    @functools.wraps(callback)
    def run(self: SimNode, *args: Any) -> Any:
        try:
            return callback(self, *args)
        except Exception as error:
            self.get_logger().error(f"{callback.__name__} failed: {type(error).__name__}: {error}")
            return args[-1] if len(args) == 2 else None  # a service's (empty) response

    return run  # type: ignore[return-value]


class SimNode(Node):
    def __init__(self) -> None:
        super().__init__("sim", automatically_declare_parameters_from_overrides=True)
        for name, default in DEFAULTS.items():
            if not self.has_parameter(name):
                self.declare_parameter(name, default)
        self.settings: NodeSettings = settings_of(self._parameter_values())
        began = time.perf_counter()
        self.sim = build_simulation(self, self.settings)
        model = self.sim.model
        self.root = model.graph.root
        joints_pub = self.create_publisher(JointState, "/joint_states", STREAM)
        clock_pub = self.create_publisher(Clock, "/clock", STREAM)
        objects_pub = self.create_publisher(TFMessage, "/sim/object_poses", STREAM)
        self.status_pub = self.create_publisher(SimulationStatus, "/sim/status", STREAM)
        outputs = RosOutputs(
            joints_pub,
            clock_pub,
            objects_pub,
            self.sim.joint_names,
            self.sim.object_names,
            self.root,
        )
        s = self.settings
        rates = Rates(
            s.every(s.joint_state_rate), s.every(s.clock_rate), s.every(s.object_pose_rate)
        )
        self.runner = SimRunner(
            self.sim,
            outputs,
            self.get_logger(),
            rates,
            s.lockstep,
            s.real_time_factor,
            s.command_sync_timeout if not s.lockstep else s.lockstep_command_timeout,
        )
        self.renderer = RenderWorker(model, s.render_shadows)
        self.meter = RateMeter(window=1.0)
        self.commands = CommandInput(self.on_command)
        inputs = MutuallyExclusiveCallbackGroup()
        self.create_subscription(
            ReparentEvent, "/scene/reparent", self.on_reparent, EVENTS, callback_group=inputs
        )
        self.create_subscription(
            SceneGraphMsg, "/scene/graph", self.on_scene_graph, LATCHED, callback_group=inputs
        )
        self.create_service(
            Trigger, "/sim/reset", self.on_reset, callback_group=MutuallyExclusiveCallbackGroup()
        )
        self.create_service(
            StepSimulation,
            "/sim/step",
            self.on_step,
            callback_group=MutuallyExclusiveCallbackGroup(),
        )
        self.create_service(
            RenderImage,
            "/sim/render",
            self.on_render,
            callback_group=MutuallyExclusiveCallbackGroup(),
        )
        self.create_timer(
            1.0 / s.status_rate,
            self.publish_status,
            callback_group=MutuallyExclusiveCallbackGroup(),
        )
        self._logged: dict[str, float] = {}
        self.runner.start()
        report = model.report
        self.get_logger().info(
            f"simulation ready: {len(self.sim.joint_names)} joints, {len(self.sim.object_names)} "
            f"objects, mode {'lockstep' if s.lockstep else 'paced'}, step "
            f"{model.timestep * 1e3:g} ms; model built in {report.seconds:.2f} s "
            f"(meshes converted {report.meshes_converted}, cached {report.meshes_reused}; "
            f"compiled model {'from the cache' if report.model_cached else 'new'}), "
            f"ready {time.perf_counter() - began:.2f} s after start"
        )

    def _parameter_values(self) -> dict[str, Any]:
        values: dict[str, Any] = {}
        for name in self.list_parameters([], 0).names:
            value = self.get_parameter(name).value
            if isinstance(value, array.array):
                value = list(value)
            if value is not None:
                values[name] = value
        return values

    # ------------------------------------------------------------ inputs
    @guarded
    def on_command(self, msg: JointState) -> None:
        try:
            outcome = self.runner.mailbox.put(msg.name, msg.position, msg.velocity)
        except CommandError as error:
            self.throttled("error", f"command refused: {error}")
            return
        if outcome.unknown:
            self.throttled(
                "warning",
                f"ignoring unknown joints in /joint_commands: {', '.join(outcome.unknown)} "
                f"(known: {', '.join(self.runner.mailbox.decoder.names)})",
            )
        if outcome.out_of_limits:
            self.throttled(
                "warning",
                "commanded beyond the joint limits (held at the limit): "
                + ", ".join(outcome.out_of_limits),
            )

    def throttled(self, level: str, message: str) -> None:
        """Log ``message`` at most once every WARN_EVERY_S seconds (per distinct text,
        so one problem repeated at 1 kHz does not hide another)."""
        now = time.monotonic()
        if now - self._logged.get(message, -math.inf) < WARN_EVERY_S:
            return
        if len(self._logged) > 256:
            self._logged.clear()
        self._logged[message] = now
        if level == "error":  # rclpy wants one severity per call site
            self.get_logger().error(message)
        else:
            self.get_logger().warning(message)

    @guarded
    def on_reparent(self, msg: ReparentEvent) -> None:
        if msg.frame not in self.sim.object_names:
            self.get_logger().info(
                f"reparent of '{msg.frame}' ignored: not a movable object of the simulation"
            )
            return
        self.runner.request("reparent", (msg.frame, msg.new_parent or self.root))

    @guarded
    def on_scene_graph(self, msg: SceneGraphMsg) -> None:
        # Every revision (also after a restart of the scene node, which counts from 1
        # again): matching grasps to the scene's parents is idempotent.
        known = self.sim.model.layout.body_of
        parents = {}
        for frame in msg.frames:
            parent = frame.parent or self.root
            if frame.name in self.sim.object_names and (parent == self.root or parent in known):
                parents[frame.name] = parent
        if parents:
            self.runner.request("parents", parents)

    # ------------------------------------------------------------ services
    @guarded
    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            stamp = self.runner.request("reset").wait(10.0)
        except TmkitError as error:
            response.success, response.message = False, error.message
            return response
        self.meter.reset()
        response.success = True
        response.message = f"reset to the start state (published time {stamp / 1e9:.3f} s)"
        return response

    @guarded
    def on_step(
        self, request: StepSimulation.Request, response: StepSimulation.Response
    ) -> StepSimulation.Response:
        steps = int(request.steps)
        per_step = self.sim.model.timestep * 20 + self.settings.lockstep_command_timeout
        try:
            stamp = self.runner.request("step", steps).wait(10.0 + steps * per_step)
        except TmkitError as error:
            response.success, response.message = False, error.message
            response.sim_time = time_msg(self.runner.stamp_ns)
            return response
        response.success = True
        response.message = f"{steps} steps"
        response.sim_time = time_msg(stamp)
        return response

    @guarded
    def on_render(
        self, request: RenderImage.Request, response: RenderImage.Response
    ) -> RenderImage.Response:
        try:
            self.renderer.check(request.camera, request.width, request.height)
            stamp = self.runner.stamp_ns
            qpos = self.runner.request("snapshot").wait(5.0)
            pixels = self.renderer.render(qpos, request.camera, request.width, request.height)
            image = pixels.wait(60.0)
        except TmkitError as error:
            response.success, response.message = False, error.message
            return response
        response.success = True
        response.message = f"{image.shape[1]}×{image.shape[0]} from {request.camera or 'overview'}"
        response.image = image_msg(image, stamp, request.camera or "overview")
        return response

    @guarded
    def publish_status(self) -> None:
        stamp = self.runner.stamp_ns
        self.meter.add(time.monotonic(), stamp / 1e9)
        status = SimulationStatus(
            sim_time=time_msg(stamp),
            real_time_factor=float(self.meter.factor),
            lockstep=self.settings.lockstep,
            steps=self.sim.steps,
            timestep=self.sim.model.timestep,
        )
        status.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(status)

    def close(self) -> None:
        self.commands.close()
        self.runner.stop()
        self.renderer.stop()


class CommandInput:
    """``/joint_commands`` on a node and a single-threaded executor of their own.

    rclpy's multi-threaded executor (which the blocking services need) delivered only
    about 300 JointState messages a second here, the single-threaded one about 5000: a
    controller sends 1000 a second of simulated time, times the real-time factor.
    """

    def __init__(self, callback: Callable[[JointState], None]) -> None:
        self.node = rclpy.create_node("sim_commands")
        self.node.create_subscription(JointState, "/joint_commands", callback, STREAM)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="commands", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and rclpy.ok():
            try:
                self.executor.spin_once(timeout_sec=0.1)
            except ExternalShutdownException:
                return

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.executor.shutdown(timeout_sec=5.0)
        self.node.destroy_node()


def main(argv: list[str] | None = None) -> int:
    # Offscreen rendering on the CPU; set before MuJoCo is first imported.
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")
    # Our own signal handling: on SIGINT/SIGTERM the simulation thread stops publishing
    # before the ROS context goes away (rclpy's handler would shut it down under it).
    # While starting, Ctrl-C is Python's KeyboardInterrupt.
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    node: SimNode | None = None
    executor: MultiThreadedExecutor | None = None
    logger = rclpy.logging.get_logger("sim")
    try:
        try:
            node = SimNode()
        except TmkitError as error:
            logger.error(f"cannot start the simulation:\n{error}")
            return EXIT_BAD_START
        except Exception as error:  # rclpy's parameter errors, a broken install, ...
            logger.error(f"cannot start the simulation: {type(error).__name__}: {error}")
            return EXIT_BAD_START
        executor = MultiThreadedExecutor(num_threads=4)
        executor.add_node(node)
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, lambda *_: stop.set())
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.close()
        if executor is not None:
            executor.shutdown(timeout_sec=5.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
