"""The planner node: serves /planner/plan (tmkit_interfaces/action/Plan).

Parameters (config/planner_node.yaml): ``domains_file`` (the registry of domains,
config/planner_domains.yaml: loaded once at start, semantics files included — a goal
only names a domain, it never supplies files or code), ``queue_goals`` (a goal that
arrives while another runs waits for it; otherwise it ends at once with BUSY),
``use_scene_node`` (start from the scene node's current scene, /scene/get_scene; else
from the domain's own scene), ``scene_timeout`` (s), ``feedback_rate`` (Hz), and the
default planning options ``task_planner``, ``motion_planner``, ``motion_timeout`` (s),
``time_budget`` (s), ``max_steps``, ``seed``, ``constraint``.

The start configuration is the goal's ``start`` when it names joints, else the latest
/joint_states, else the scene's defaults. Planning runs on the planning thread
(:mod:`tmkit_planner.worker`), never on an executor thread; an executor thread waits for
it, publishing feedback and passing a cancel on (planning stops within 200 ms). Every
goal ends with a result code and message: a bad goal never crashes the node.
"""

from __future__ import annotations

import dataclasses
import sys
import threading
import time
from typing import Any

import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from tmkit.errors import TmkitError
from tmkit.plan.text import format_plan
from tmkit.scene.meshes import MeshCache
from tmkit.semantics.errors import SemanticsError
from tmkit.task.errors import TaskError
from tmkit.task.writer import problem_text
from tmkit.tmp import ConstraintMode, Outcome, TmpOptions, TmpProblem
from tmkit.tmp.domains import read_registry
from tmkit.tmp.errors import TmpError
from tmkit.tmp.registered import LoadedDomain, load_domain
from tmkit_interfaces.action import Plan
from tmkit_interfaces.srv import GetScene
from tmkit_planner.convert import (
    OUTCOME_CODES,
    RequestError,
    feedback_msg,
    plan_msg,
    scene_of,
    start_of,
    statistics_msg,
)
from tmkit_planner.worker import Job, PlanningWorker

EXIT_OK = 0
EXIT_BAD_CONFIGURATION = 2
R = Plan.Result
WAIT_PERIOD = 0.01  # s between checks of a running job (cancel, feedback)


class PlannerNode(Node):
    def __init__(self) -> None:
        super().__init__("planner")
        declare = self.declare_parameter
        declare("domains_file", "config/planner_domains.yaml")
        declare("queue_goals", False)
        declare("use_scene_node", True)
        declare("scene_timeout", 5.0)
        declare("feedback_rate", 10.0)
        declare("task_planner", "smt")
        declare("motion_planner", "RRTConnect")
        declare("motion_timeout", 3.0)
        declare("time_budget", 120.0)
        declare("max_steps", 10)
        declare("seed", 1)
        declare("constraint", "informed")
        value = self.value
        self.queue_goals = bool(value("queue_goals"))
        self.use_scene_node = bool(value("use_scene_node"))
        self.scene_timeout = float(value("scene_timeout"))
        self.feedback_period = 1.0 / max(1e-3, float(value("feedback_rate")))
        self.options = TmpOptions(
            task_planner=str(value("task_planner")),
            motion_planner=str(value("motion_planner")),
            motion_timeout=float(value("motion_timeout")),
            time_budget=float(value("time_budget")) or None,
            max_steps=int(value("max_steps")),
            seed=int(value("seed")),
            constraint=ConstraintMode.named(str(value("constraint"))),
        )
        began = time.monotonic()
        specs = read_registry(str(value("domains_file")))
        meshes = MeshCache()  # the domains share their robot's meshes: each is read once
        self.domains: dict[str, LoadedDomain] = {
            name: load_domain(s, meshes) for name, s in specs.items()
        }
        self.group = ReentrantCallbackGroup()
        self.lock = threading.Lock()
        self.active = 0
        self.jobs: dict[bytes, Job] = {}
        self.latest_joints: JointState | None = None
        self.worker = PlanningWorker()
        self.create_subscription(
            JointState, "/joint_states", self.on_joint_states, 10, callback_group=self.group
        )
        self.scene_client = self.create_client(
            GetScene, "/scene/get_scene", callback_group=self.group
        )
        self.server = ActionServer(
            self,
            Plan,
            "/planner/plan",
            self.execute,
            goal_callback=lambda _goal: GoalResponse.ACCEPT,
            cancel_callback=self.on_cancel,
            callback_group=self.group,
        )
        self.get_logger().info(
            f"serving /planner/plan for {len(self.domains)} domain(s): "
            f"{', '.join(self.domains)} (loaded in {time.monotonic() - began:.1f} s)"
        )

    def value(self, name: str) -> Any:
        return self.get_parameter(name).value

    # ------------------------------------------------------------------ inputs
    def on_joint_states(self, msg: JointState) -> None:
        self.latest_joints = msg

    def on_cancel(self, handle: Any) -> CancelResponse:
        job = self.jobs.get(bytes(handle.goal_id.uuid))
        if job is not None:
            job.request_cancel()
        return CancelResponse.ACCEPT

    def fetch_scene(self) -> Any:
        if not self.scene_client.wait_for_service(timeout_sec=self.scene_timeout):
            raise RequestError(
                R.INVALID_START,
                f"the scene node's /scene/get_scene did not appear within {self.scene_timeout:g} s",
            )
        future = self.scene_client.call_async(GetScene.Request())
        done = threading.Event()
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(self.scene_timeout) or future.result() is None:
            raise RequestError(R.INVALID_START, "the scene node did not send its scene")
        return future.result().scene

    # ------------------------------------------------------------------ requests
    def request(self, goal: Any) -> tuple[TmpProblem, TmpOptions, int]:
        """The problem, options and scene revision of a goal (``RequestError`` if bad)."""
        loaded = self.domains.get(goal.domain)
        if loaded is None:
            known = ", ".join(sorted(self.domains)) or "none"
            raise RequestError(
                R.UNKNOWN_DOMAIN, f"no domain '{goal.domain}' is registered (known: {known})"
            )
        options = loaded.options(self.options)
        overrides: dict[str, Any] = {}
        if goal.task_planner:
            overrides["task_planner"] = goal.task_planner
        if goal.motion_planner:
            overrides["motion_planner"] = goal.motion_planner
        for name in ("motion_timeout", "time_budget"):
            if getattr(goal, name) != 0.0:
                overrides[name] = float(getattr(goal, name))
        if goal.max_steps:
            overrides["max_steps"] = int(goal.max_steps)
        if goal.seed:
            overrides["seed"] = int(goal.seed)
        try:
            options = options.with_(**overrides)
        except TmkitError as error:
            raise RequestError(R.INVALID_GOAL, str(error)) from None
        spec = loaded.spec.problems.get(goal.problem or loaded.spec.default_problem)
        own_start = spec is not None and bool(spec.start_scene)
        revision = 0
        scene = None
        base = None
        if self.use_scene_node and not own_start:
            msg = self.fetch_scene()
            scene = scene_of(msg, loaded.scene)
            revision = int(msg.revision)
            if list(msg.variables) == list(scene.variables.names):
                base = scene.variables.configuration(list(msg.default_configuration))
        try:
            problem = loaded.problem(
                goal.problem,
                goal_scene=goal.goal_scene,
                goal_facts=list(goal.goal_facts),
                start_scene=scene,
                revision=revision,
            )
        except TmpError as error:
            raise RequestError(R.UNKNOWN_DOMAIN, str(error)) from None
        config = base if base is not None else problem.start_config
        if self.latest_joints is not None:
            config = start_of(self.latest_joints, problem.start_scene, config, strict=False)
        if goal.start.name:
            config = start_of(goal.start, problem.start_scene, config, strict=True)
        return dataclasses.replace(problem, start_config=config), options, revision

    def execute(self, handle: Any) -> Any:
        began = time.monotonic()
        goal = handle.request
        with self.lock:
            if self.active and not self.queue_goals:
                return self.finish(
                    handle,
                    began,
                    R.BUSY,
                    "another goal is being planned and "
                    "queue_goals is false: try again when it is done",
                )
            self.active += 1
        try:
            try:
                problem, options, revision = self.prepare(handle, goal, began)
            except RequestError as error:
                return self.finish(handle, began, error.code, error.message)
            except Exception as error:  # never a crashed node: the goal gets the reason
                code, message = classify(error)
                return self.finish(handle, began, code, message)
            if handle.is_cancel_requested:
                return self.finish(handle, began, R.CANCELED, "canceled while being prepared")
            job = Job(problem, options)
            key = bytes(handle.goal_id.uuid)
            self.jobs[key] = job
            try:
                self.worker.submit(job)
                self.wait(handle, job, began)
            finally:
                self.jobs.pop(key, None)
            return self.answer(handle, began, goal, job, revision)
        finally:
            with self.lock:
                self.active -= 1

    def prepare(self, handle: Any, goal: Any, began: float) -> tuple[TmpProblem, TmpOptions, int]:
        """:meth:`request` on a thread of its own (the scene's answer and building the
        problem can take seconds), with "setup" feedback at ``feedback_rate`` meanwhile:
        a client that watches for feedback sees a live server."""
        outcome: list[Any] = []
        done = threading.Event()

        def run() -> None:
            try:
                outcome.append(self.request(goal))
            except BaseException as error:  # handed to the executor thread, raised there
                outcome.append(error)
            finally:
                done.set()

        thread = threading.Thread(target=run, name="planner-prepare", daemon=True)
        thread.start()
        last = 0.0
        while not done.wait(WAIT_PERIOD):
            now = time.monotonic()
            if now - last >= self.feedback_period:
                last = now
                handle.publish_feedback(feedback_msg(None, now - began))
        thread.join()
        if isinstance(outcome[0], BaseException):
            raise outcome[0]
        prepared: tuple[TmpProblem, TmpOptions, int] = outcome[0]
        return prepared

    def wait(self, handle: Any, job: Job, began: float) -> None:
        """Until the job is done: pass a cancel on; feedback at every change of phase
        (each phase is seen, however short) and at ``feedback_rate`` in between."""
        last = 0.0
        shown = 0  # phase changes published
        while not job.done.wait(WAIT_PERIOD):
            if handle.is_cancel_requested or not rclpy.ok(context=self.context):
                job.request_cancel()
            now = time.monotonic()
            shown = self.publish_phase_changes(handle, job, shown, now - began)
            if now - last >= self.feedback_period:
                last = now
                handle.publish_feedback(
                    feedback_msg(job.progress, now - began, queued=not job.started)
                )
        self.publish_phase_changes(handle, job, shown, time.monotonic() - began)

    @staticmethod
    def publish_phase_changes(handle: Any, job: Job, shown: int, elapsed: float) -> int:
        """Feedback for the phase changes after the first ``shown``; how many now."""
        changes = job.phase_changes
        while shown < len(changes):
            handle.publish_feedback(feedback_msg(changes[shown], elapsed))
            shown += 1
        return shown

    def answer(self, handle: Any, began: float, goal: Any, job: Job, revision: int) -> Any:
        if job.error is not None:
            code, message = classify(job.error)
            if code == R.INTERNAL_ERROR:
                self.get_logger().error(f"goal for '{goal.domain}' failed: {message}")
            return self.finish(handle, began, code, message)
        result = job.result
        if result is None:  # cancelled before it started
            return self.finish(handle, began, R.CANCELED, "canceled while queued")
        message = "" if result.found else result.message
        latency = job.stop_latency()
        if result.outcome is Outcome.CANCELED and latency is not None:
            message = f"canceled: planning stopped {latency:.3f} s after the cancel request"
        out = R()
        if result.problem is not None:
            out.task_facts = problem_text(result.problem, result.problem.spell)
        if result.outcome is Outcome.SUCCESS and result.plan is not None:
            header = Header(
                stamp=self.get_clock().now().to_msg(), frame_id=job.problem.start_scene.root
            )
            out.plan = plan_msg(result.plan, header, goal.domain, revision)
            out.plan_text = format_plan(result.plan)
        return self.finish(
            handle,
            began,
            OUTCOME_CODES[result.outcome],
            message,
            out,
            result.statistics,
        )

    def finish(
        self,
        handle: Any,
        began: float,
        code: int,
        message: str,
        result: Any = None,
        statistics: Any = None,
    ) -> Any:
        out = result if result is not None else R()
        out.error_code = code
        out.error_message = message
        total = time.monotonic() - began
        if statistics is not None:
            out.statistics = statistics_msg(statistics, total)
        else:
            out.statistics.total_time = total
        if code == R.SUCCESS:
            handle.succeed()
            self.get_logger().info(f"planned in {total:.2f} s")
        elif code == R.CANCELED and handle.is_cancel_requested:
            handle.canceled()
            self.get_logger().info(f"goal canceled after {total:.2f} s")
        else:
            handle.abort()
            self.get_logger().warning(f"goal ended with code {code}: {message}")
        return out

    def shutdown(self) -> None:
        for job in list(self.jobs.values()):
            job.cancel.cancel()
        self.worker.stop()


def classify(error: BaseException) -> tuple[int, str]:
    """The result code and message of an error a planning run raised."""
    text = str(error)
    if isinstance(error, SemanticsError):
        return R.INTERNAL_ERROR, f"the domain semantics failed: {text}"
    if isinstance(error, TaskError):
        if "undeclared" in error.message or "unknown" in error.message:
            return R.UNKNOWN_OBJECT, text
        return R.INVALID_GOAL, text
    if isinstance(error, TmkitError):
        return R.INVALID_GOAL, text
    return R.INTERNAL_ERROR, f"{type(error).__name__}: {error}"


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv)
    node: PlannerNode | None = None
    try:
        try:
            node = PlannerNode()
        except (TmkitError, ParameterException) as error:
            rclpy.logging.get_logger("planner").error(f"cannot start the planner:\n{error}")
            return EXIT_BAD_CONFIGURATION
        # goals waiting in the queue each hold an executor thread: keep some free
        executor = MultiThreadedExecutor(num_threads=8)
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
