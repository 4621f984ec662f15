"""``tmkit demo [NAME]``: run a shipped demo end to end, as any ROS client would.

It starts the demo's node graph (scene, planner, controller, simulation, recorder),
waits until every node is up, runs the demo's stages in order — each one a client of
the graph's services and actions — and stops the graph, so the recorder closes its
MCAP file. Progress goes to the terminal; node output to ``OUT/logs/NAME.log``. It
ends with a summary and where the outputs are, and exits non-zero naming the stage
that failed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tmkit.errors import TmkitError

DEFAULT_DEMO = "scene"


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="run a shipped demo end to end (default: the main job)",
        description="Start the demo's node graph, run its stages through the graph's "
        "services and actions, and write the outputs.",
    )
    parser.add_argument("name", nargs="?", default=None, help=f"the demo (default: {DEFAULT_DEMO})")
    parser.add_argument("--list", action="store_true", help="list the demos and exit")
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: out/NAME)"
    )
    parser.set_defaults(run=run)


def config_dir() -> Path:
    root = os.environ.get("TMKIT_ROOT")
    return (Path(root) if root else Path.cwd()) / "config"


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


STAGES: dict[str, Callable[[DemoRun], None]] = {
    "scene": stage_scene,
    "plan": stage_plan,
    "execute": stage_execute,
}


def run(args: argparse.Namespace) -> int:
    from tmkit.demo.spec import available_demos, read_demo

    directory = config_dir() / "demos"
    if args.list:
        for name in available_demos(directory):
            spec = read_demo(directory, name)
            print(f"{name:12s} {spec.description}")
        return 0
    spec = read_demo(directory, args.name or DEFAULT_DEMO)
    missing = [s for s in spec.stages if s not in STAGES]
    if missing:
        raise StageError(f"demo '{spec.name}' lists stages this version cannot run: {missing}")
    out = (args.out or Path("out") / spec.name).resolve()
    out.mkdir(parents=True, exist_ok=True)
    say(f"{spec.name}: {spec.description}")
    say(f"outputs in {out}")
    return _run_demo(spec, out)


def _run_demo(spec: Any, out: Path) -> int:
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from tmkit.bag.summary import format_summary, summarize
    from tmkit.cli.graph_session import GraphError, GraphSession, with_parameters
    from tmkit.launch.graph_file import read_graph

    graph = with_parameters(read_graph(spec.graph), spec.node_parameters(out))
    started = time.monotonic()
    stage = "launch"
    with GraphSession(graph, out / "logs", say, os.environ) as session:
        names = ", ".join(n.name for n in graph.nodes)
        say(f"stage launch: starting {len(graph.nodes)} nodes ({names})")
        try:
            session.wait_until_up(spec.up_timeout)
        except GraphError as error:
            raise StageError(
                f"stage launch failed: {error} (node logs in {out / 'logs'})"
            ) from None
        context = Context()
        rclpy.init(context=context)
        node = rclpy.create_node("tmkit_demo", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        run = DemoRun(spec=spec, out=out, node=node, executor=executor)
        run.timings.append(("launch", time.monotonic() - started))
        try:
            for stage in spec.stages:
                say(f"stage {stage}")
                t0 = time.monotonic()
                STAGES[stage](run)
                session.check()
                run.timings.append((stage, time.monotonic() - t0))
        except GraphError as error:
            raise StageError(f"stage {stage} failed: {error}") from None
        except StageError as error:
            raise StageError(f"stage {stage} failed: {error.message}") from None
        finally:
            executor.shutdown()
            node.destroy_node()
            context.try_shutdown()
        say("stopping the graph")
        session.stop()
    recordings = sorted(out.glob("recording*.mcap"), key=lambda p: p.stat().st_mtime)
    say("summary:")
    for stage, seconds in run.timings:
        say(f"  {stage:10s} {seconds:7.2f} s")
    for what, text in run.summary:
        say(f"  {what}: {text}")
    if recordings:
        summary = summarize(recordings[-1])
        say(f"  recording: {recordings[-1]}")
        for line in format_summary(summary).splitlines()[:40]:
            say(f"    {line}")
    say(f"done in {time.monotonic() - started:.1f} s; outputs in {out}")
    sys.stdout.flush()
    return 0
