"""Figures of the control node against the MuJoCo simulation (Baxter, config/scenes/baxter).

    source scripts/env.sh && python bench/bench_control.py [--seconds 60] [--seeds 10]
    source scripts/env.sh && python bench/bench_control.py --quick   # 5 s runs, 2 seeds

Starts the scene node, the simulation (paced to the wall clock) and the control node
(its 1 kHz loop on the wall clock, its process on the last CPU: ``loop_cpu``) as
processes, brings the arms to the neutral pose, then executes plans that move both
arms through waypoints around it (untimed, so the controller times them) for
``--seconds`` (default 10; the issue's figure is over 60).
Joint states may be 100 ms late before the controller holds (not 20 ms: a stall of
another job on the shared machine must not end the measurement).
Prints ``figure | goal | measured`` rows:

* the loop: achieved rate, period p50/p99/max, overruns (> 1.1 ms), tick execution
  p99, QP (update + solve) p50/p99 — from the node's 1 s LoopStatistics windows: rate,
  overruns and max are exact over the run; p50 and p99 are the median over the windows
  (and the worst window in brackets);
* joint tracking RMS and max: the error the controller's tolerances see (where it wanted
  each arm joint at a tick minus what it measured then), RMS over ControllerState
  samples (50 Hz) while moving, max from the Execute results (every tick) — in that run,
  and in a second run with the controller on the simulation's time (the robot is only
  tracked as planned on the wall clock when the simulation keeps the wall clock's pace:
  on a loaded machine it may not; on sim time it always does);
* the simulation's real-time factor in each run;
* plan execution end to end, over ``--seeds`` runs of the whole default graph (recorder,
  scene, simulation in lockstep, controller on its time, planner): each run starts the
  objects up to ``--random-offset`` m (x and y, uniform, by the run's seed) from where
  the scene believes them, plans the Sussman anomaly through /planner/plan (the same
  seed for the motion planners) and executes it through /control/execute. A run
  succeeds when the execution does and every object ends within 1 cm of where the plan
  puts it. The offsets are drawn for each object on its own, so a block on another may
  overhang it by up to twice the offset: a finger can land on the block below. The
  placement error of each object is its true final position (/sim/object_poses)
  against the plan's, median and max over the runs that succeeded: horizontally (how
  well it was put) and in space (with its height: the blocks semantics release a block
  2 mm over its support, so a stack's top block rests ~6 mm under the plan's pose).
  The real-time factor is simulated over wall time while executing, with the
  controller answering every joint state (the lockstep handshake): the nodes in the
  loop.

The machine is shared (two cores): expect noise, and outliers from other jobs.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from support.control_rig import (  # noqa: E402 (after the sys.path line)
    LEFT_ARM,
    NEUTRAL,
    RIGHT_ARM,
    ControlProbe,
    go_neutral,
    start_rig,
)
from support.e2e_graph import (  # noqa: E402
    SUSSMAN_START,
    GraphProbe,
    latest_poses,
    lockstep_parameters,
    plan_and_execute,
    plan_final_positions,
    running_graph,
)
from support.ros import NodeProcess, exclusive_domain, ros_env  # noqa: E402

#: An object farther than this from where the plan puts it fails the run, m.
GOAL_TOLERANCE_M = 0.01

#: Waypoints (offsets from the neutral pose, rad, per arm joint) the plans go through.
OFFSETS = (
    (0.3, -0.3, 0.2, 0.4, 0.2, -0.3, 0.3),
    (-0.2, 0.2, -0.3, -0.3, -0.2, 0.3, -0.2),
    (0.1, -0.2, 0.3, 0.3, 0.3, -0.2, 0.1),
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
)


def motion_plan() -> Any:
    """An Execute plan moving both arms through OFFSETS and back to neutral."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from tmkit_interfaces.msg import PlanSegment, PlanStep, TaskMotionPlan

    names = [*RIGHT_ARM, *LEFT_ARM]
    neutral = np.array([*NEUTRAL, *NEUTRAL])
    points = [neutral] + [neutral + np.array([*o, *(-x for x in o)]) for o in OFFSETS]
    trajectory = JointTrajectory(joint_names=names)
    trajectory.points = [JointTrajectoryPoint(positions=list(p)) for p in points]
    plan = TaskMotionPlan(variables=names, start=list(neutral))
    plan.steps = [
        PlanStep(
            action="MOVE", segments=[PlanSegment(kind=PlanSegment.MOTION, trajectory=trajectory)]
        )
    ]
    return plan


@dataclass
class Run:
    windows: list
    states: list
    status: list
    results: list


def run(
    seconds: float,
    sim_time: bool,
    control_params: Sequence[str] = (),
    during: Callable[[], contextlib.AbstractContextManager[object]] | None = None,
) -> Run:
    """One measured run of ``seconds``: the control node on the wall clock or on the
    simulation's time (driven by its joint states), with ``control_params`` added to
    its parameters and ``during()`` entered for the measured time (a load)."""
    import rclpy
    from rclpy.context import Context

    from tmkit_interfaces.action import Execute
    from tmkit_interfaces.msg import ControllerState, LoopStatistics, SimulationStatus

    started: list[NodeProcess] = []
    log_dir = Path(tempfile.mkdtemp(prefix="bench-control-"))
    cache = Path(tempfile.gettempdir()) / "tmkit-bench-control-cache"
    with exclusive_domain() as domain:
        env = ros_env(domain)
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        probe: ControlProbe | None = None
        try:
            # A 100 ms fault threshold: a stall of another job on the shared machine must
            # not end a measurement (the 20 ms default is the integration test's).
            params = ["statistics_period:=1.0", "state_timeout:=0.1", *control_params]
            if sim_time:
                params.append("use_sim_time:=true")
            start_rig(env, log_dir, cache, started=started, control_params=params)
            probe = ControlProbe(context)
            windows = probe.subscribe(LoopStatistics, "/control/statistics")
            states = probe.subscribe(ControllerState, "/control/state")
            status = probe.subscribe(SimulationStatus, "/sim/status")
            probe.spin_for(2.0)  # past the simulation's first second
            go_neutral(probe, attempts=3)
            plan = motion_plan()
            with during() if during is not None else contextlib.nullcontext():
                first_window, first_state = len(windows), len(states)
                first_status = len(status)
                end = time.monotonic() + seconds
                results = []
                while time.monotonic() < end:
                    handle = probe.send(probe.execute, Execute.Goal(plan=plan))
                    results.append(probe.result(handle, timeout=seconds + 120.0).result)
                probe.spin_for(1.5)
            return Run(
                windows[first_window + 1 : len(windows) - 1],
                states[first_state:],
                status[first_status:],
                results,
            )
        finally:
            if probe is not None:
                probe.close()
            for process in reversed(started):
                process.stop()
            context.try_shutdown()


def tracking(measured: Run) -> tuple[float, float, int]:
    """RMS over the ControllerState samples while moving, max over every tick, samples."""
    arm = [*RIGHT_ARM, *LEFT_ARM]
    errors = []
    for state in measured.states:
        if state.holding:
            continue
        index = {n: i for i, n in enumerate(state.joint_names)}
        errors.extend(abs(state.error.positions[index[n]]) for n in arm)
    rms = float(np.sqrt(np.mean(np.square(errors)))) if errors else float("nan")
    worst = max((r.max_tracking_error for r in measured.results), default=float("nan"))
    return rms, worst, len(errors)


def qp_alone_figures(solves: int = 20_000) -> list[tuple[str, str, str]]:
    """The QP with its workspace term on (approaches, grasps), alone in this process: a
    7-joint arm's Jacobian drifting slowly, random twists and references, the box of a
    tick (rows: p50 and p99 of update + solve, over every solve and over the solves
    where a bound is active, which Clarabel answers; the others are the Cholesky
    solve's). The CPU wake-up latency is held at 0 µs while it runs, as the loop
    process holds it by default (``cpu_latency``)."""
    from tmkit_control.realtime import hold_cpu_latency

    latency_fd, _ = hold_cpu_latency(0)
    try:
        return _qp_alone_figures(solves)
    finally:
        if latency_fd is not None:
            os.close(latency_fd)


def _qp_alone_figures(solves: int) -> list[tuple[str, str, str]]:
    from tmkit.control.qp import CorrectionQP

    rng = np.random.default_rng(0)
    k = 7
    qp = CorrectionQP(k)
    J = rng.normal(size=(6, k)) * 0.5
    weights = np.array([100.0, 100.0, 100.0, 10.0, 10.0, 10.0])
    lo, hi = np.full(k, -0.5), np.full(k, 0.5)
    times = np.zeros(solves)
    by_clarabel = np.zeros(solves, dtype=bool)
    for i in range(solves):
        J += rng.normal(size=J.shape) * 1e-3
        before = qp.interior
        qp.solve(J, rng.normal(size=6) * 0.05, weights, rng.normal(size=k) * 0.3, lo, hi)
        times[i] = qp.last_time
        by_clarabel[i] = qp.interior == before
        if i % 10 == 0:
            time.sleep(0.0005)  # as in the loop: the caches go cold between ticks
    t = times[100:] * 1e6
    active = t[by_clarabel[100:]]
    free = t[~by_clarabel[100:]]
    share = 100.0 * len(active) / len(t)
    return [
        ("QP with the workspace term, alone: p50", "-", f"{np.median(t):.1f} µs"),
        (
            "QP with the workspace term, alone: p99",
            "≤ 60 µs",
            f"{np.percentile(t, 99):.1f} µs ({qp.failures} fell back)",
        ),
        (
            "  no bound active (Cholesky, exact): p50 / p99",
            "-",
            f"{np.median(free):.1f} / {np.percentile(free, 99):.1f} µs" if len(free) else "none",
        ),
        (
            f"  a bound active (Clarabel, {share:.0f} % of solves): p50 / p99",
            "≤ 60 µs",
            f"{np.median(active):.1f} / {np.percentile(active, 99):.1f} µs"
            if len(active)
            else "none",
        ),
    ]


def figures(wall: Run, sim: Run, seconds: float) -> list[tuple[str, str, str]]:
    windows = wall.windows
    if not windows:
        raise RuntimeError("no loop statistics were received")
    cycles = sum(w.cycles for w in windows)
    elapsed = sum(w.window for w in windows)
    overruns = sum(w.overruns for w in windows)

    def spread(values: list[float], scale: float, unit: str) -> str:
        return f"{np.median(values) * scale:.1f} {unit} (worst window {max(values) * scale:.1f})"

    rows = [
        (
            "measured (wall-clock run)",
            f"{seconds:.0f} s",
            f"{elapsed:.1f} s, {len(wall.results)} plans",
        ),
        ("loop rate", "1000 Hz", f"{cycles / elapsed:.1f} Hz"),
        ("loop period p50", "1.0 ms", spread([w.period_p50 for w in windows], 1e3, "ms")),
        ("loop period p99", "≤ 1.1 ms", spread([w.period_p99 for w in windows], 1e3, "ms")),
        ("loop period max", "-", f"{max(w.period_max for w in windows) * 1e3:.2f} ms"),
        (
            "overruns (period > 1.1 ms)",
            "< 0.1 %",
            f"{100.0 * overruns / cycles:.3f} % ({overruns} of {cycles})",
        ),
        ("tick execution p99", "-", spread([w.exec_p99 for w in windows], 1e6, "µs")),
        (
            "QP update + solve p50, in the loop (no workspace term: closed form)",
            "-",
            spread([w.qp_p50 for w in windows], 1e6, "µs"),
        ),
        (
            "QP update + solve p99, in the loop (no workspace term: closed form)",
            "≤ 60 µs",
            spread([w.qp_p99 for w in windows], 1e6, "µs"),
        ),
        *qp_alone_figures(),
        ("loop scheduling", "-", windows[-1].scheduling),
    ]
    for label, measured in (("wall clock", wall), ("sim time", sim)):
        rms, worst, samples = tracking(measured)
        failed = [r for r in measured.results if r.error_code != 0]
        rtf = [s.real_time_factor for s in measured.status if s.real_time_factor > 0.0]
        rows += [
            (
                f"joint tracking RMS, {label}",
                "≤ 2 mrad",
                f"{rms * 1e3:.2f} mrad ({samples} samples)",
            ),
            (f"joint tracking max, {label}", "-", f"{worst * 1e3:.2f} mrad"),
            (
                f"plans that failed, {label}",
                "0",
                f"{len(failed)} of {len(measured.results)}"
                + (f" ({failed[0].error_string})" if failed else ""),
            ),
            (
                f"simulation real-time factor, {label} run",
                "1.0",
                f"{np.median(rtf):.3f} (min {min(rtf):.3f})" if rtf else "n/a",
            ),
        ]
    return rows


@dataclass
class SeedRun:
    """One plan-and-execute run of the graph: its seed, whether it succeeded (and why
    not), each object's placement error (m: in space, horizontally, and its height
    over the plan's), the simulated and wall seconds of the execution, and the
    execution's largest tracking errors (rad, m)."""

    seed: int
    failure: str
    placement: dict[str, float]
    horizontal: dict[str, float]
    height: dict[str, float]
    sim_s: float
    wall_s: float
    max_tracking: float
    max_workspace: float


@contextlib.contextmanager
def environment(values: dict[str, str]) -> Iterator[None]:
    """``values`` in this process's environment while the block runs (the launcher's
    probe joins the environment's ROS domain)."""
    saved = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def execution_run(seed: int, random_offset: float, cache: Path) -> SeedRun:
    """The Sussman anomaly planned and executed in the lockstep graph, objects offset
    by up to ``random_offset`` m drawn with ``seed``."""
    import rclpy
    from rclpy.context import Context
    from tf2_msgs.msg import TFMessage

    out = Path(tempfile.mkdtemp(prefix=f"bench-execution-{seed}-"))
    sim = {"random_offset": random_offset, "seed": seed}
    parameters = lockstep_parameters(out / "recording.mcap", [SUSSMAN_START], cache, sim=sim)
    with exclusive_domain() as domain, environment(ros_env(domain)):
        context = Context()
        rclpy.init(context=context, domain_id=domain)
        probe = GraphProbe(context)
        try:
            with running_graph(os.environ, out / "logs", parameters) as session:
                poses = probe.subscribe(TFMessage, "/sim/object_poses")
                run = plan_and_execute(probe, context, domain="sussman", seed=seed + 1)
                session.check()
                final = latest_poses(poses[-5:])
        finally:
            probe.close()
            context.try_shutdown()
    if run.plan.error_code != 0:
        failure = f"planning failed ({run.plan.error_code}): {run.plan.error_message} ({out})"
        return SeedRun(seed, failure, {}, {}, {}, 0.0, 0.0, 0.0, 0.0)
    planned = plan_final_positions(run.plan.plan_text, [SUSSMAN_START])
    placement = {n: float(np.linalg.norm(final[n][:3] - p)) for n, p in planned.items()}
    horizontal = {n: float(np.linalg.norm(final[n][:2] - p[:2])) for n, p in planned.items()}
    height = {n: float(final[n][2] - p[2]) for n, p in planned.items()}
    result = run.execution
    failure = "" if result.error_code == 0 else f"code {result.error_code}: {result.error_string}"
    far = [n for n, e in placement.items() if e > GOAL_TOLERANCE_M]
    if not failure and far:
        failure = "off the goal: " + ", ".join(f"{n} {placement[n] * 1e3:.1f} mm" for n in far)
    if failure:
        failure += f" (logs and recording in {out})"
    else:
        shutil.rmtree(out, ignore_errors=True)
    return SeedRun(
        seed,
        failure,
        placement,
        horizontal,
        height,
        run.sim_steps * 1e-3,
        run.wall_s,
        result.max_tracking_error,
        result.max_workspace_error,
    )


def execution_figures(runs: list[SeedRun], random_offset: float) -> list[tuple[str, str, str]]:
    ok = [r for r in runs if not r.failure]
    failures = "; ".join(f"seed {r.seed}: {r.failure}" for r in runs if r.failure)
    rows = [
        (
            f"Sussman plans executed (lockstep, objects ±{random_offset * 100:g} cm)",
            f"{len(runs)} of {len(runs)}",
            f"{len(ok)} of {len(runs)}" + (f" ({failures})" if failures else ""),
        )
    ]
    # where a run failed, its objects were not put anywhere: placement is of the others
    names = sorted({n for r in ok for n in r.placement})

    def spread(values: list[float]) -> str:
        return (
            f"median {np.median(values) * 1e3:.2f} mm, max {max(values) * 1e3:.2f} mm "
            f"({len(values)} runs that succeeded)"
        )

    for name in names:
        placed = [r for r in ok if name in r.placement]
        heights = [r.height[name] for r in placed]
        rows += [
            (
                f"placement error of {name}, horizontal",
                "≤ 5 mm",
                spread([r.horizontal[name] for r in placed]),
            ),
            (
                f"placement error of {name}, in space",
                "≤ 10 mm",
                spread([r.placement[name] for r in placed]),
            ),
            (
                f"height of {name} over the plan's",
                "-",
                f"median {np.median(heights) * 1e3:+.2f} mm (the semantics release a block "
                "2 mm over its support: CLEARANCE)",
            ),
        ]
    timed = [r for r in runs if r.wall_s > 0.0]
    if timed:
        factors = [r.sim_s / r.wall_s for r in timed]
        rows += [
            (
                "simulation real-time factor, lockstep with the nodes in the loop",
                "≥ 10×",
                f"{np.median(factors):.2f}× (min {min(factors):.2f}, max {max(factors):.2f}; "
                f"{np.median([r.sim_s for r in timed]):.1f} s simulated per run)",
            ),
            (
                "execution wall time per run",
                "-",
                f"median {np.median([r.wall_s for r in timed]):.1f} s",
            ),
            (
                "joint tracking max while executing (lockstep)",
                "-",
                f"median {np.median([r.max_tracking for r in timed]) * 1e3:.2f} mrad, "
                f"max {max(r.max_tracking for r in timed) * 1e3:.2f} mrad",
            ),
            (
                "end-effector workspace error max (lockstep)",
                "-",
                f"max {max(r.max_workspace for r in timed) * 1e3:.2f} mm",
            ),
        ]
    return rows


def print_table(rows: list[tuple[str, str, str]]) -> None:
    width = max(len(r[0]) for r in rows)
    goal_width = max(len(r[1]) for r in rows)
    print(f"| {'figure':<{width}} | {'goal':<{goal_width}} | measured |")
    print(f"|{'-' * (width + 2)}|{'-' * (goal_width + 2)}|----------|")
    for figure, goal, measured in rows:
        print(f"| {figure:<{width}} | {goal:<{goal_width}} | {measured} |", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds", type=float, default=10.0, help="measured time (60 for the issue's figure)"
    )
    parser.add_argument("--seeds", type=int, default=10, help="plan-and-execute runs")
    parser.add_argument(
        "--random-offset", type=float, default=0.01, help="object start offsets, ± m in x and y"
    )
    parser.add_argument("--quick", action="store_true", help="5 s loop runs and 2 seeds")
    args = parser.parse_args(argv)
    if args.quick:
        args.seconds, args.seeds = 5.0, 2
    # The wall-clock loop as a real-time deployment runs it: its process on a CPU of its
    # own (the default graph leaves it anywhere: bench_control_load.py measures both).
    pinned = [f"loop_cpu:={(os.cpu_count() or 1) - 1}"]
    rows = figures(run(args.seconds, False, pinned), run(args.seconds, True), args.seconds)
    print_table(rows)
    print()
    cache = Path(tempfile.gettempdir()) / "tmkit-bench-control-cache"
    runs = []
    for seed in range(args.seeds):
        runs.append(execution_run(seed, args.random_offset, cache))
        outcome = runs[-1].failure or "ok"
        print(f"seed {seed}: {outcome}", file=sys.stderr, flush=True)
    print_table(execution_figures(runs, args.random_offset))
    return 0


if __name__ == "__main__":
    sys.exit(main())
