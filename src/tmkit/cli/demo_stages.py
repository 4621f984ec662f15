"""The stages of ``tmkit demo`` that talk to the running graph, each a plain ROS client:

- ``scene``: ask the scene node for its scene (``/scene/get_scene``), write ``scene.txt``;
- ``plan``: ask the planner node for the plan (``/planner/plan``), show its feedback,
  write ``plan.tmp`` and ``facts.pddl``;
- ``execute``: execute the plan through the control node (``/control/execute``), show
  the step being executed, then measure where the objects are (``/sim/object_poses``,
  once they have come to rest) against where the plan put them (its kinematic replay
  over the start scene) and write ``placement.txt``; an object farther than the demo's
  ``placement_tolerance`` fails the stage.

The ``render`` stage needs the finished recording and runs after the graph has stopped
(:mod:`tmkit.cli.demo_cmd`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tmkit.errors import TmkitError

#: s the objects get to come to rest after the execution ends, before they are measured.
SETTLE_TIME = 1.0


@dataclass
class DemoRun:
    """What the stages share: the output directory, the ROS node, and the results."""

    spec: Any
    out: Path
    node: Any
    executor: Any
    summary: list[tuple[str, str]] = field(default_factory=list)
    timings: list[tuple[str, float]] = field(default_factory=list)
    scene: Any = None  # tmkit_interfaces/SceneGraph at the start
    robot_description: str = ""
    plan_result: Any = None  # tmkit_interfaces/action/Plan result
    execute_result: Any = None  # tmkit_interfaces/action/Execute result
    object_poses: Any = None  # the latest tf2_msgs/TFMessage of /sim/object_poses
    placements: tuple[Any, ...] = ()  # tmkit.render.placement.Placement, worst first


class StageError(TmkitError):
    """A demo stage failed; the message names it."""


def say(text: str) -> None:
    print(f"[demo] {text}", flush=True)


def _wait_future(run: DemoRun, future: Any, timeout: float, what: str) -> Any:
    deadline = time.monotonic() + timeout
    while not future.done():
        run.executor.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise StageError(f"no answer from {what} within {timeout:g} s")
    return future.result()


def stage_scene(run: DemoRun) -> None:
    """Ask the scene node for its scene; write a summary of it."""
    from tmkit_interfaces.srv import GetScene

    client = run.node.create_client(GetScene, "/scene/get_scene")
    if not client.wait_for_service(timeout_sec=30.0):
        raise StageError("the scene node does not offer /scene/get_scene")
    response = _wait_future(run, client.call_async(GetScene.Request()), 30.0, "/scene/get_scene")
    scene = response.scene
    run.scene, run.robot_description = scene, response.robot_description
    joints = [f for f in scene.frames if f.joint_type != 0]
    movable = [f.name for f in scene.frames if any("moveable" in g.types for g in f.geometry)]
    lines = [
        f"scene revision {scene.revision}, from {', '.join(scene.source_files)}",
        f"{len(scene.frames)} frames, {len(joints)} joints, {len(scene.variables)} variables, "
        f"{len(scene.allowed_collisions)} allowed collision pairs",
        f"movable objects: {', '.join(movable) or 'none'}",
    ]
    (run.out / "scene.txt").write_text("\n".join(lines) + "\n")
    for line in lines:
        say(f"  {line}")
    run.summary.append(("scene", f"{len(scene.frames)} frames, {len(movable)} movable objects"))


PHASES = {0: "setup", 1: "task", 2: "motion", 3: "verify"}


def _action(run: DemoRun, kind: Any, name: str) -> Any:
    from rclpy.action import ActionClient

    client = ActionClient(run.node, kind, name)
    if not client.wait_for_server(timeout_sec=30.0):
        raise StageError(f"no action server {name}")
    return client


def _send(run: DemoRun, client: Any, goal: Any, name: str, timeout: float, feedback: Any) -> Any:
    handle = _wait_future(
        run, client.send_goal_async(goal, feedback_callback=feedback), 30.0, f"{name} (goal)"
    )
    if not handle.accepted:
        raise StageError(f"{name} rejected the goal")
    try:
        return _wait_future(run, handle.get_result_async(), timeout, f"{name} (result)").result
    except StageError:
        _wait_future(run, handle.cancel_goal_async(), 10.0, f"{name} (cancel)")
        raise


def stage_plan(run: DemoRun) -> None:
    """Ask the planner node for the plan; write the plan file and the task facts."""
    from tmkit_interfaces.action import Plan

    request = run.spec.plan
    client = _action(run, Plan, "/planner/plan")
    goal = Plan.Goal(domain=request.domain, problem=request.problem, goal_scene=request.goal_scene)
    shown: dict[str, Any] = {"at": 0.0, "phase": None}

    def feedback(message: Any) -> None:
        f = message.feedback
        now = time.monotonic()
        if f.phase != shown["phase"] or now - shown["at"] >= 1.0:
            shown.update(at=now, phase=f.phase)
            action = f"; refining {f.current_action}" if f.current_action else ""
            say(
                f"  {f.phase_name:6s} horizon {f.horizon}, task plans {f.task_plans}, "
                f"operators refined {f.operators_refined} (failed {f.operators_failed}), "
                f"{f.elapsed:.1f} s{action}"
            )

    result = _send(run, client, goal, "/planner/plan", request.timeout, feedback)
    if result.error_code != 0:
        raise StageError(f"the planner answered {result.error_code}: {result.error_message}")
    run.plan_result = result
    (run.out / "plan.tmp").write_text(result.plan_text)
    (run.out / "facts.pddl").write_text(result.task_facts)
    stats = result.statistics
    actions = [step.action for step in result.plan.steps if step.action]
    for i, action in enumerate(actions, start=1):
        say(f"  {i:2d}. {action}")
    run.summary += [
        (
            "plan time",
            f"{stats.total_time:.2f} s (task {stats.task_time:.2f} s, "
            f"motion {stats.motion_time:.2f} s)",
        ),
        (
            "task plans tried",
            f"{stats.task_plans} (refinements {stats.refinements_tried}, "
            f"failed {stats.refinements_failed}, cache hits {stats.cache_hits})",
        ),
        ("plan", f"{len(actions)} actions, horizon {stats.horizon}: {run.out / 'plan.tmp'}"),
    ]


def stage_execute(run: DemoRun) -> None:
    """Execute the plan through the control node; report progress and the outcome."""
    from tmkit_interfaces.action import Execute

    if run.plan_result is None:
        raise StageError("there is no plan to execute (the demo lists no plan stage before it)")
    client = _action(run, Execute, "/control/execute")
    goal = Execute.Goal(plan=run.plan_result.plan)
    shown = {"step": -1}

    def feedback(message: Any) -> None:
        f = message.feedback
        if f.step != shown["step"]:
            shown["step"] = f.step
            say(f"  step {f.step + 1} of {f.step_count}: {f.action or '(motion)'}")

    _watch_object_poses(run)
    started = time.monotonic()
    result = _send(run, client, goal, "/control/execute", 1800.0, feedback)
    run.execute_result = result
    if result.error_code != 0:
        raise StageError(
            f"execution failed with code {result.error_code} after {result.steps_completed} "
            f"steps: {result.error_string}"
        )
    run.summary += [
        (
            "execution time",
            f"{time.monotonic() - started:.1f} s ({result.duration:.1f} s of motion)",
        ),
        (
            "tracking",
            f"max joint error {result.max_tracking_error * 1e3:.1f} mrad, "
            f"max workspace error {result.max_workspace_error * 1e3:.1f} mm",
        ),
    ]
    _check_placement(run)


def _watch_object_poses(run: DemoRun) -> None:
    """Keep the latest true object poses the simulation publishes."""
    from rclpy.qos import QoSProfile
    from tf2_msgs.msg import TFMessage

    def keep(message: Any) -> None:
        run.object_poses = message

    run.node.create_subscription(TFMessage, "/sim/object_poses", keep, QoSProfile(depth=1))


def _check_placement(run: DemoRun) -> None:
    """Measure each object against the plan's final pose of it; fail beyond tolerance."""
    from tmkit_scene.convert import graph_of

    from tmkit.plan.text import parse_plan
    from tmkit.render.placement import placement_errors, planned_final_poses
    from tmkit.render.plan_replay import replay_plan

    deadline = time.monotonic() + SETTLE_TIME
    while time.monotonic() < deadline or run.object_poses is None:
        run.executor.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline + 10.0:
            raise StageError("no /sim/object_poses message: cannot measure the placement")
    graph = graph_of(run.scene, run.robot_description)
    plan_text = run.plan_result.plan_text
    timeline = replay_plan(
        parse_plan(plan_text, "plan.tmp"), graph, source="plan.tmp", text=plan_text
    )
    planned = planned_final_poses(timeline)
    measured = {}
    for t in run.object_poses.transforms:
        p, q = t.transform.translation, t.transform.rotation
        measured[t.child_frame_id] = [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
    placements = placement_errors(planned, measured)
    run.placements = placements
    lines = ["object: position error, orientation error (plan's final pose vs. simulation)"]
    lines += [p.describe() for p in placements]
    (run.out / "placement.txt").write_text("\n".join(lines) + "\n")
    for line in lines[1:]:
        say(f"  placed {line}")
    if not placements:
        run.summary.append(("worst placement error", "no movable objects"))
        return
    worst = placements[0]
    run.summary.append(("worst placement error", worst.describe()))
    tolerance = run.spec.placement_tolerance
    if worst.position_error > tolerance:
        raise StageError(
            f"{worst.name} ended {worst.position_error * 1000:.1f} mm from where the plan put "
            f"it (tolerance {tolerance * 1000:.0f} mm; see {run.out / 'placement.txt'})"
        )


def wait_until_recorded(run: DemoRun, recorder: str, nodes: set[str], timeout: float) -> None:
    """Before the graph stops: wait (up to ``timeout`` s) until the node ``recorder``
    subscribes to every topic the graph's ``nodes`` publish, so a short run loses no topic
    to the recorder's discovery still under way; name the topics it never heard."""
    deadline = time.monotonic() + timeout
    missing: list[str] = []
    while True:
        missing = []
        for topic, _ in run.node.get_topic_names_and_types():
            publishers = {p.node_name for p in run.node.get_publishers_info_by_topic(topic)}
            if not publishers & nodes:
                continue
            readers = {s.node_name for s in run.node.get_subscriptions_info_by_topic(topic)}
            if recorder not in readers:
                missing.append(topic)
        if not missing or time.monotonic() > deadline:
            break
        run.executor.spin_once(timeout_sec=0.1)
    if missing:
        say(f"  the recorder did not subscribe to {', '.join(sorted(missing))} in {timeout:g} s")


STAGES: dict[str, Callable[[DemoRun], None]] = {
    "scene": stage_scene,
    "plan": stage_plan,
    "execute": stage_execute,
}
