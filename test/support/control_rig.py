"""The control node with a real simulation, for integration tests and the benchmark:
starting the scene node, the MuJoCo simulation node and the control node as
processes; a probe node in the calling process (action clients, subscriptions); a
thread that steps a lockstep simulation; and Baxter grasp configurations by damped
least squares on the scene's own kinematics, with plans built from them.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from support.ros import REPO_ROOT, NodeProcess, start_node, wait_until

SCENE = REPO_ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
CONTROL_YAML = REPO_ROOT / "config" / "control_node.yaml"
SIM_YAML = REPO_ROOT / "config" / "sim_node.yaml"
RIGHT_ARM = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")
LEFT_ARM = tuple(n.replace("right_", "left_") for n in RIGHT_ARM)
#: The Baxter's untucked "neutral" arms: hands in front, pointing down.
NEUTRAL = (0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0)
FINGERS = ("r_gripper_l_finger_joint", "l_gripper_l_finger_joint")
FINGER_OPEN = 0.020833
SIM_READY = "simulation ready"
CONTROL_READY = "controlling"


@dataclass
class Rig:
    scene: NodeProcess | None  # None: the scene node runs elsewhere
    sim: NodeProcess
    control: NodeProcess

    def processes(self) -> list[NodeProcess]:
        return [p for p in (self.control, self.sim, self.scene) if p is not None]


def start_rig(
    env: dict[str, str],
    log_dir: Path,
    cache: Path,
    *,
    lockstep: bool = False,
    sim_params: Sequence[str] = (),
    control_params: Sequence[str] = (),
    started: list[NodeProcess] | None = None,
    timeout: float = 120.0,
    with_scene: bool = True,
) -> Rig:
    """Scene node, simulation (paced, or lockstep with a command handshake) and control
    node, each ready; appended to ``started`` as they start. The robot starts at the
    scene's default configuration (all zero: arms out, fingers closed); see
    :func:`neutral_goal` to bring it to the neutral pose. ``with_scene=False`` leaves
    the scene node out: the simulation and the controller take the scene of one that runs
    elsewhere on the graph."""
    started = [] if started is None else started
    scene = None
    if with_scene:
        scene = start_node(
            "tmkit_scene",
            "scene_node",
            env,
            log_dir,
            ros_args=["-p", f"scene_files:=['{SCENE}']"],
        )
        started.append(scene)
    sim_args = ["--params-file", str(SIM_YAML), "-p", f"cache_dir:={cache}"]
    if lockstep:
        sim_args += ["-p", "mode:=lockstep", "-p", "lockstep_command_timeout:=1.0"]
    for p in sim_params:
        sim_args += ["-p", p]
    sim = start_node("tmkit_sim", "sim_node", env, log_dir, ros_args=sim_args)
    started.append(sim)
    # Overrides in a second parameter file: a -p on the command line would lose to the
    # node's own entry in the first one.
    overrides: dict[str, Any] = {"use_sim_time": True} if lockstep else {}
    for p in control_params:
        name, _, value = p.partition(":=")
        overrides[name] = yaml.safe_load(value)
    override_file = log_dir / "control_overrides.yaml"
    override_file.write_text(yaml.safe_dump({"control": {"ros__parameters": overrides}}))
    control_args = ["--params-file", str(CONTROL_YAML), "--params-file", str(override_file)]
    control = start_node("tmkit_control", "control_node", env, log_dir, ros_args=control_args)
    started.append(control)
    for process, marker in ((sim, SIM_READY), (control, CONTROL_READY)):
        wait_until(
            lambda p=process, m=marker: m in p.log() or not p.alive(),
            timeout,
            f"{process.name} to be ready",
        )
        if not process.alive():
            raise RuntimeError(f"{process.name} exited:\n{process.log()[-3000:]}")
    return Rig(scene, sim, control)


class ControlProbe:
    """A node of the calling process: the control node's actions and topics."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from control_msgs.action import FollowJointTrajectory
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor

        from tmkit_interfaces.action import Execute

        self.node = rclpy.create_node("control_probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.follow = ActionClient(
            self.node, FollowJointTrajectory, "/control/follow_joint_trajectory"
        )
        self.execute = ActionClient(self.node, Execute, "/control/execute")
        self.received: dict[str, list[Any]] = {}
        self._lock = threading.Lock()

    def subscribe(self, msg_type: type, topic: str, best_effort: bool = False) -> list[Any]:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        qos = QoSProfile(
            depth=1000,
            reliability=ReliabilityPolicy.BEST_EFFORT
            if best_effort
            else ReliabilityPolicy.RELIABLE,
        )
        received: list[Any] = []
        self.received[topic] = received
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def spin_until(self, predicate: Callable[[], Any], timeout: float, what: str) -> Any:
        """Spin until ``predicate`` returns something other than None/False/empty."""
        deadline = time.monotonic() + timeout
        while True:
            self.executor.spin_once(timeout_sec=0.02)
            value = predicate()
            if value is not None and (isinstance(value, np.ndarray) or value):
                return value
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def send(
        self, client: Any, goal: Any, timeout: float = 30.0, feedback: list | None = None
    ) -> Any:
        """The goal handle (``accepted`` may be false)."""
        self.spin_until(client.server_is_ready, timeout, "the action server")
        future = client.send_goal_async(
            goal, feedback_callback=(feedback.append if feedback is not None else None)
        )
        return self.spin_until(
            lambda: future.done() and future.result(), timeout, "the goal response"
        )

    def result(self, handle: Any, timeout: float = 120.0) -> Any:
        future = handle.get_result_async()
        self.spin_until(future.done, timeout, "the result")
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


class Stepper:
    """Steps a lockstep simulation through /sim/step from a thread of its own (the
    control node answers each state, so each step waits for its command)."""

    def __init__(self, context: Any, steps_per_call: int = 20) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from tmkit_interfaces.srv import StepSimulation

        self.node = rclpy.create_node("control_test_stepper", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.client = self.node.create_client(StepSimulation, "/sim/step")
        self.request = StepSimulation.Request(steps=steps_per_call)
        self.steps = 0
        self.failure: str | None = None
        self._running = True
        self._paused = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while self._running and not self.client.wait_for_service(timeout_sec=0.5):
            pass
        while self._running:
            if self._paused.is_set():
                time.sleep(0.01)
                continue
            future = self.client.call_async(self.request)
            while self._running and not future.done():
                self.executor.spin_once(timeout_sec=0.05)
            if future.done():
                response = future.result()
                if not response.success:
                    self.failure = response.message
                    time.sleep(0.05)
                else:
                    self.steps += self.request.steps

    def pause(self, paused: bool = True) -> None:
        if paused:
            self._paused.set()
        else:
            self._paused.clear()

    def close(self) -> None:
        self._running = False
        self._thread.join(5.0)
        self.executor.shutdown()
        self.node.destroy_node()


def neutral_goal(seconds: float = 4.0) -> Any:
    """A FollowJointTrajectory goal taking both arms to the neutral pose and opening
    both grippers in ``seconds``."""
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = [*RIGHT_ARM, *LEFT_ARM, *FINGERS]
    positions = [*NEUTRAL, *NEUTRAL, FINGER_OPEN, FINGER_OPEN]
    whole = int(seconds)
    goal.trajectory.points = [
        JointTrajectoryPoint(
            positions=positions,
            velocities=[0.0] * len(positions),
            time_from_start=Duration(sec=whole, nanosec=round((seconds - whole) * 1e9)),
        )
    ]
    return goal


def go_neutral(probe: ControlProbe, timeout: float = 120.0, attempts: int = 1) -> None:
    """Bring the robot to the neutral pose with open grippers (a trajectory goal; tried
    again from where it stopped, up to ``attempts`` times)."""
    for attempt in range(attempts):
        handle = probe.send(probe.follow, neutral_goal())
        if not handle.accepted:
            raise RuntimeError("the neutral-pose goal was rejected")
        result = probe.result(handle, timeout).result
        if result.error_code == 0:
            return
        if attempt + 1 == attempts:
            raise RuntimeError(f"the neutral-pose goal failed: {result.error_string}")
        probe.spin_for(1.0)


# ---------------------------------------------------------------------------- planning
def baxter_graph() -> Any:
    from tmkit.scene.compose import load_scene

    return load_scene([SCENE], load_meshes=False)


def neutral_configuration(graph: Any) -> np.ndarray:
    q = graph.variables.default().vector.copy()
    for arm in (RIGHT_ARM, LEFT_ARM):
        for name, value in zip(arm, NEUTRAL, strict=True):
            q[graph.variables.index_of(name)] = value
    for finger in FINGERS:
        q[graph.variables.index_of(finger)] = FINGER_OPEN
    return q


def top_down(position: Sequence[float]) -> np.ndarray:
    """The pose of a gripper frame at ``position`` pointing down (its z to world −z),
    its x along world x (the fingers close along world y)."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = position
    return T


def solve_ik(
    graph: Any, tip: str, T_target: np.ndarray, q0: np.ndarray, arm: Sequence[str]
) -> np.ndarray:
    """Joint values (all variables) with ``tip`` at ``T_target``, moving only ``arm``:
    damped least squares on the scene's Pinocchio model, within the joint limits."""
    from tmkit.control.poses import PoseWork
    from tmkit.scene.kinematics import KinematicModel

    model = KinematicModel(graph)
    table = graph.variables
    idx = table.indices(list(arm))
    q = np.array(q0, dtype=np.float64)
    work, error = PoseWork(), np.zeros(6)
    for _ in range(500):
        work.error(T_target, model.T_world(tip, q), error)
        if np.linalg.norm(error[:3]) < 1e-6 and np.linalg.norm(error[3:]) < 1e-5:
            return q
        J = model.jacobian(tip, q)[:, idx]
        step = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), error)
        q[idx] = np.clip(q[idx] + step, table.lower[idx], table.upper[idx])
    raise RuntimeError(f"no IK solution for {tip} at {T_target[:3, 3]}")


def pick_plan(
    graph: Any, block: str = "block_a", lift: float = 0.10, start: np.ndarray | None = None
) -> tuple[Any, dict[str, np.ndarray]]:
    """A TaskMotionPlan (message) that picks ``block`` with the right hand from above
    (pre-grasp ``lift`` m over it, down, grasp, up again), untimed; and its
    configurations by name."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from tmkit_interfaces.msg import PlanSegment, PlanStep, TaskMotionPlan

    q_start = neutral_configuration(graph) if start is None else start
    p_block = graph.T_world(block)[:3, 3]
    q_above = solve_ik(
        graph,
        "end_effector_grasp",
        top_down(p_block + np.array([0.0, 0.0, lift])),
        q_start,
        RIGHT_ARM,
    )
    q_grasp = solve_ik(graph, "end_effector_grasp", top_down(p_block), q_above, RIGHT_ARM)
    idx = graph.variables.indices(list(RIGHT_ARM))

    def motion(*configurations: np.ndarray) -> PlanSegment:
        trajectory = JointTrajectory(joint_names=list(RIGHT_ARM))
        trajectory.points = [JointTrajectoryPoint(positions=list(c[idx])) for c in configurations]
        return PlanSegment(kind=PlanSegment.MOTION, trajectory=trajectory)

    plan = TaskMotionPlan(variables=list(graph.variables.names), start=list(q_start))
    plan.steps = [
        PlanStep(
            action=f"PICK-UP {block}",
            segments=[
                motion(q_start, q_above),
                motion(q_above, q_grasp),
                PlanSegment(
                    kind=PlanSegment.REPARENT, frame=block, new_parent="end_effector_grasp"
                ),
            ],
        ),
        PlanStep(action=f"LIFT {block}", segments=[motion(q_grasp, q_above)]),
    ]
    return plan, {"start": q_start, "above": q_above, "grasp": q_grasp}
