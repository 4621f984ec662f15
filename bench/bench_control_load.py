"""The control loop's timing while the planner works at full load on the other core.

    source scripts/env.sh && python bench/bench_control_load.py [--seconds 20] [--quick]

The control node (its 1 kHz loop on the wall clock, SCHED_FIFO) executes plans in the
MuJoCo simulation as in ``bench_control.py``, once with nothing else running and then
with task-motion planning (``tmkit plan``, blocks N = 6 on Baxter, one seed after
another) pinned to CPU 0 for the whole measured time: with the loop's process on CPU 1
and the CPU wake-up latency held at 0 µs (the default ``cpu_latency``), and once more
without holding it (``cpu_latency: -1``), to show what the setting buys. Beside them,
the machine's floor: the controller's own wall-clock loop (sleep to an absolute
deadline, busy-wait the last 50 µs, SCHED_FIFO, CPU 1) with a tick that does nothing,
with and without the same load. Prints ``figure | goal | measured`` rows; overruns are
periods above 1.1 ms. The machine is shared (two cores, a virtual machine whose host takes time
now and then): the floor says what no loop on it can beat.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_control import print_table, run  # noqa: E402 (after the sys.path line)

LOAD_CPU, LOOP_CPU = 0, 1
BLOCKS = ROOT / "config" / "domains" / "blocks"

#: The empty loop of the floor: the controller's own wall-clock loop
#: (tmkit_control.realtime) with a tick that does nothing, in its own process; prints
#: "p99 overruns max".
EMPTY_LOOP = """
import gc, sys, time
import numpy as np
from tmkit.control.statistics import LoopRing
from tmkit_control.realtime import (
    hold_cpu_latency, pin_to_cpu, run_wall_clock, try_realtime_priority,
)
seconds, cpu, latency = float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
try_realtime_priority(80)
pin_to_cpu(cpu)
held = hold_cpu_latency(latency)
capacity = int(seconds / 0.001) + 1000
ring = LoopRing(np.zeros(capacity), np.zeros(capacity), np.zeros(capacity), np.zeros(1, np.int64))
stop = np.zeros(1)
end = time.monotonic() + seconds


def tick(now, dt, lead):
    if now >= end:
        stop[0] = 1.0
    return 0.0


gc.collect()
gc.freeze()
run_wall_clock(0.001, tick, ring, stop, busy_wait=5e-5, between=lambda: None)
periods = np.sort(ring.period[1 : int(ring.counter[0])])
print(np.percentile(periods, 99), float(np.mean(periods > 0.0011)), periods[-1])
"""


def planner_command(output: Path) -> str:
    """A shell loop of task-motion plans (blocks N = 6), a new seed each time, each
    written to ``output``."""
    start, goal = BLOCKS / "blocks-6-start.robray", BLOCKS / "blocks-6-goal.robray"
    domain = ROOT / "config" / "domains" / "grid-blocksworld" / "domain.pddl"
    semantics = BLOCKS / "semantics.py"
    return (
        "seed=1; while true; do "
        f"tmkit plan {start} {domain} {semantics} -g {goal} --seed $seed -o {output} "
        "> /dev/null 2>&1; seed=$((seed + 1)); done"
    )


@contextlib.contextmanager
def planner_load() -> Iterator[None]:
    """Task-motion planning on CPU ``LOAD_CPU`` while the block runs."""
    output = Path(tempfile.mkdtemp(prefix="bench-control-load-")) / "plan.tmp"
    process = subprocess.Popen(
        ["bash", "-c", planner_command(output)],
        cwd=ROOT,
        start_new_session=True,
    )
    os.sched_setaffinity(process.pid, {LOAD_CPU})  # before the shell starts its first plan
    try:
        yield
    finally:
        os.killpg(process.pid, 15)
        process.wait()


def floor(seconds: float, loaded: bool) -> tuple[float, float, float]:
    """The empty loop's p99 (s), overrun fraction and max (s)."""
    with planner_load() if loaded else contextlib.nullcontext():
        done = subprocess.run(
            [sys.executable, "-c", EMPTY_LOOP, str(seconds), str(LOOP_CPU), "0"],
            capture_output=True,
            text=True,
            check=True,
        )
    p99, overruns, worst = (float(v) for v in done.stdout.split())
    return p99, overruns, worst


def loop_figures(windows: list) -> tuple[float, float, float, float, float]:
    """Rate (Hz), period p99 (median over windows, s), overrun fraction, max period (s),
    QP p99 (median over windows, s)."""
    if not windows:
        raise RuntimeError("no loop statistics were received")
    cycles = sum(w.cycles for w in windows)
    elapsed = sum(w.window for w in windows)
    return (
        cycles / elapsed,
        float(np.median([w.period_p99 for w in windows])),
        sum(w.overruns for w in windows) / cycles,
        max(w.period_max for w in windows),
        float(np.median([w.qp_p99 for w in windows])),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="each measured run")
    parser.add_argument("--quick", action="store_true", help="8 s runs")
    args = parser.parse_args(argv)
    seconds = 8.0 if args.quick else args.seconds
    if (os.cpu_count() or 1) < 2:
        print("needs two CPUs", file=sys.stderr)
        return 1
    pinned = [f"loop_cpu:={LOOP_CPU}"]
    runs = [
        ("idle machine", [], None),
        ("planner on CPU 0, loop on CPU 1", pinned, planner_load),
        (
            "planner on CPU 0, loop on CPU 1, latency not held",
            [*pinned, "cpu_latency:=-1"],
            planner_load,
        ),
    ]
    rows: list[tuple[str, str, str]] = []
    for name, params, load in runs:
        measured = run(seconds, False, params, load)
        rate, p99, overruns, worst, qp = loop_figures(measured.windows)
        failures = [r.error_string for r in measured.results if r.error_code != 0]
        failed = len(failures)
        first = f" (first: {failures[0][:120]})" if failures else ""
        rows += [
            (f"{name}: rate", "1000 Hz", f"{rate:.1f} Hz"),
            (f"{name}: period p99", "≤ 1.1 ms", f"{p99 * 1e3:.3f} ms (max {worst * 1e3:.1f})"),
            (f"{name}: overruns", "< 0.1 %", f"{100 * overruns:.3f} %"),
            (f"{name}: QP p99", "≤ 60 µs", f"{qp * 1e6:.0f} µs"),
            (f"{name}: executions failed", "0", f"{failed} of {len(measured.results)}{first}"),
        ]
        print(f"{name}: done", file=sys.stderr, flush=True)
    for loaded in (False, True):
        p99, overruns, worst = floor(seconds, loaded)
        name = "empty loop (floor), " + ("planner on CPU 0" if loaded else "idle machine")
        rows += [
            (f"{name}: period p99", "-", f"{p99 * 1e3:.3f} ms (max {worst * 1e3:.1f})"),
            (f"{name}: overruns", "-", f"{100 * overruns:.3f} %"),
        ]
    print_table(rows)
    print(f"\n(each run {seconds:g} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
