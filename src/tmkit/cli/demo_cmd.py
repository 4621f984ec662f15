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

    out: Path
    node: Any
    executor: Any
    summary: list[tuple[str, str]] = field(default_factory=list)
    timings: list[tuple[str, float]] = field(default_factory=list)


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


STAGES: dict[str, Callable[[DemoRun], None]] = {"scene": stage_scene}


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
        run = DemoRun(out=out, node=node, executor=executor)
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
