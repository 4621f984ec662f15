"""Figures of the motion layer on the Baxter + table + 6 blocks (config/scenes/baxter).

    source scripts/env.sh && python bench/bench_motion.py [--quick] [--seeds N]

Prints ``figure | goal | measured`` rows:

- per planner, the time of a whole plan (IK goal states, planning, simplification,
  timing, the 1 cm re-check) for the right arm from its rest pose to a top grasp of
  block_b (finger contacts with the block allowed, any rotation about the vertical),
  median over seeds (the planning part alone in brackets), with the share of seeds
  solved; also with a wall between the hand's start and the block ("walled");
- IK: time per collision-free solution of that grasp;
- validity checks per second (the chain's collision check from Python, and through
  OMPL's C++ calling it);
- the independent re-check of a planned motion, per segment and per check;
- a straight 10 cm lift; the models of a graph after a reparent; cancel latency.

The machine is shared by other engineers: expect noise; measure briefly.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
ARM = ("right_arm_mount", "end_effector_grasp")
FINGERS = (
    "r_gripper_l_finger",
    "r_gripper_l_finger_tip",
    "r_gripper_r_finger",
    "r_gripper_r_finger_tip",
)


def top_grasp(position: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = position
    return T


def median_time(fn: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3g} ms"


def cancel_latency(name: str) -> float:
    """Seconds from a cancel to the planner's return, on a problem with no solution: a
    one-link arm whose goal lies behind a post it cannot pass (no wrap-around)."""
    from tmkit.motion import CancelToken, MotionCancelledError, MotionPlanner, MotionSettings
    from tmkit.scene import Box, Frame, Geometry, Joint, JointKind, Limits, SceneGraph
    from tmkit.scene.transforms import from_translation_rpy

    link = Frame(
        "link",
        "world",
        joint=Joint(JointKind.REVOLUTE, (0.0, 0.0, 1.0), "j", limits=Limits(-3.0, 3.0, 1.0)),
    )
    body = Frame(
        "body",
        "link",
        from_translation_rpy((0.3, 0.0, 0.0)),
        geometry=(Geometry(Box((0.4, 0.02, 0.02))),),
    )
    tip = Frame("tip", "link", from_translation_rpy((0.5, 0.0, 0.0)))
    post = Frame(
        "post",
        "world",
        from_translation_rpy((0.3, 0.0, 0.0)),
        geometry=(Geometry(Box((0.05, 0.05, 0.2))),),
    )
    scene = SceneGraph.from_frames([link, body, tip, post])
    start = scene.variables.configuration([1.0])
    token = CancelToken()
    marks: list[float] = []

    def cancel() -> None:
        time.sleep(0.3)
        marks.append(time.monotonic())
        token.cancel()

    thread = threading.Thread(target=cancel)
    thread.start()
    with contextlib.suppress(MotionCancelledError):
        MotionPlanner(MotionSettings(planner=name, timeout=10.0)).plan_to_configuration(
            scene, start, "world", "tip", [-1.0], cancel=token
        )
    stopped = time.monotonic()
    thread.join()
    return stopped - marks[0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 seeds and fewer planners")
    parser.add_argument("--seeds", type=int, default=10, help="seeds per planner (default 10)")
    args = parser.parse_args()
    seeds = 3 if args.quick else args.seeds

    from tmkit.motion import (
        PLANNER_NAMES,
        MotionPlanner,
        MotionPlanningError,
        MotionSettings,
        Orientation,
        PoseGoal,
        verify_segment,
    )
    from tmkit.motion.models import ModelCache
    from tmkit.motion.validity import ChainValidity, CollisionLog
    from tmkit.scene import Box, Frame, Geometry
    from tmkit.scene.compose import load_scene
    from tmkit.scene.transforms import from_translation_rpy

    scene = load_scene([SCENE])
    q0 = scene.variables.default()
    for finger in FINGERS:
        scene = scene.allow_collision("block_b", finger)
    block = scene.T_world("block_b", q0)[:3, 3]
    goal = PoseGoal(top_grasp(block), Orientation.ABOUT_Z)
    wall = Frame(
        "wall",
        "world",
        from_translation_rpy((0.75, -0.55, 0.05)),
        geometry=(Geometry(Box((0.35, 0.02, 0.5))),),
    )
    walled = scene.add(wall)
    planner = MotionPlanner()
    start_walled = planner.solve_ik(
        walled, q0, *ARM, PoseGoal(top_grasp(np.array([0.6, -0.72, 0.0])), Orientation.ABOUT_Z)
    )[0]
    planner.plan_to_pose(scene, q0, *ARM, goal)  # warm up: models, Pinocchio, OMPL
    rows: list[tuple[str, str, str]] = []

    names = ["RRTConnect", "RRT", "BiTRRT", "LazyPRM", "EST", "SBL", "KPIECE1"]
    names = names if args.quick else list(PLANNER_NAMES)
    for problem, graph, start in (("open", scene, q0), ("walled", walled, start_walled)):
        for name in names:
            totals, planning, solved = [], [], 0
            timeout = 5.0
            for seed in range(1, seeds + 1):
                settings = MotionSettings(planner=name, seed=seed, timeout=timeout)
                began = time.perf_counter()
                try:
                    result = planner.plan_to_pose(graph, start, *ARM, goal, settings=settings)
                except MotionPlanningError:
                    totals.append(time.perf_counter() - began)
                    continue
                totals.append(time.perf_counter() - began)
                planning.append(result.statistics.planning_time)
                solved += 1
            goal_text = "≤ 0.5 s" if name == "RRTConnect" else "report"
            planned = f" (planning {ms(statistics.median(planning))})" if planning else ""
            rows.append(
                (
                    f"plan to a block grasp, {problem}: {name}"
                    + (" [ours]" if name in {"BiTRRT", "LazyPRM", "EST", "SBL"} else ""),
                    goal_text,
                    f"{ms(statistics.median(totals))}{planned}, solved {solved}/{seeds}",
                )
            )
            print(f"[bench_motion] {problem} {name}: {rows[-1][2]}", file=sys.stderr, flush=True)

    # IK: time per collision-free solution (one descent sequence per seed).
    ik_times, ik_found = [], 0
    for seed in range(1, 11):
        began = time.perf_counter()
        found = planner.solve_ik(scene, q0, *ARM, goal, count=6, settings=MotionSettings(seed=seed))
        ik_times.append((time.perf_counter() - began) / len(found))
        ik_found += len(found)
    rows.append(
        ("IK of the grasp, per collision-free solution", "≤ 10 ms", ms(statistics.median(ik_times)))
    )

    # Validity checks per second.
    chain = planner.models.chain(scene, *ARM, q0)
    # No collision-frame queries (the log's), to count the checks alone.
    validity = ChainValidity(planner.models.models(scene).checker, chain, CollisionLog(0))
    rng = np.random.default_rng(0)
    samples = [rng.uniform(chain.lower, chain.upper) for _ in range(2000)]
    began = time.perf_counter()
    for q in samples:
        validity.is_valid(q)
    python_rate = len(samples) / (time.perf_counter() - began)
    result = planner.plan_to_pose(walled, start_walled, *ARM, goal)
    stats = result.statistics
    through_ompl = stats.validity_checks / max(stats.planning_time + stats.simplify_time, 1e-9)
    rows.append(
        (
            "validity checks per second, from Python (random arm configurations)",
            "≥ 10000 /s",
            f"{python_rate:.0f} /s",
        )
    )
    rows.append(
        (
            "validity checks per second, inside OMPL (walled RRTConnect)",
            "≥ 10000 /s",
            f"{through_ompl:.0f} /s",
        )
    )

    # The independent re-check.
    cache = ModelCache()
    verify_segment(walled, start_walled, result.segment, models=cache)
    report = verify_segment(walled, start_walled, result.segment, models=cache)
    verify_time = median_time(
        lambda: verify_segment(walled, start_walled, result.segment, models=cache), 5
    )
    rows.append(
        (
            f"1 cm re-check of a planned motion ({result.segment.waypoints.shape[0]} waypoints, "
            f"{stats.path_length:.2f} rad)",
            "≤ 50 ms",
            f"{ms(verify_time)}, {report.checks} checks ({verify_time / report.checks * 1e6:.0f} "
            f"µs each), largest step {report.largest_step * 1e3:.1f} mm",
        )
    )

    # A straight lift, the models after a reparent, cancel latency.
    above = planner.plan_to_pose(
        scene,
        q0,
        *ARM,
        PoseGoal(top_grasp(block + np.array([0.0, 0.0, 0.06])), Orientation.ABOUT_Z),
    ).final
    lift = median_time(lambda: planner.translate(scene, above, *ARM, (0.0, 0.0, 0.1)), 5)
    rows.append(("straight 10 cm lift (5 mm IK steps, verified)", "≤ 100 ms", ms(lift)))
    fresh = ModelCache()
    fresh.models(scene)
    held = scene.reparent("block_b", "end_effector_grasp", above)
    began = time.perf_counter()
    fresh.chain(held, *ARM, above)
    rows.append(
        (
            "models of a graph after a reparent (kinematics, collision, chain)",
            "≤ 20 ms",
            ms(time.perf_counter() - began),
        )
    )
    latencies = [cancel_latency(name) for name in ("RRTConnect", "PRM", "SBL", "LazyPRM")]
    rows.append(
        ("cancel latency (RRTConnect, PRM, SBL, LazyPRM; worst)", "≤ 100 ms", ms(max(latencies)))
    )

    width = max(len(r[0]) for r in rows)
    goal_width = max(len(r[1]) for r in rows)
    print(f"{'figure':<{width}} | {'goal':<{goal_width}} | measured")
    print(f"{'-' * width}-|-{'-' * goal_width}-|-{'-' * 30}")
    for figure, goal_text, measured in rows:
        print(f"{figure:<{width}} | {goal_text:<{goal_width}} | {measured}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
