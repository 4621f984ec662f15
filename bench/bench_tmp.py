"""Task–motion planning figures on the Baxter: the demos, the constraints compared, and
the two task planners inside the loop.

    source scripts/env.sh && python bench/bench_tmp.py [--full]

Each problem runs in a fresh process (for its peak memory); the inputs are loaded first
and not timed (the planner node loads them once when it starts). A run is timed from the
task problem to the verified plan (facts, grounding, the loop, verification), wall and
CPU time; the machine is shared (2 cores), so both are shown. Figures:

* the Sussman anomaly over 10 seeds (median; goal ≤ 2 s);
* blocksworld with N blocks (quick: N = 3 and 6; ``--full``: 3 to 8, 3 seeds each;
  goal: N = 6 ≤ 15 s), with the share of task and motion time, task plans tried and
  peak memory;
* the original's self-comparison: the informed constraint (the operator in its state)
  against the naive one (the whole plan) and the collision-derived one, on problems
  where refinements fail — block_c put anywhere (a free choice among every table cell
  for the original-style script, among the reachable ones for ours); the naive runs
  get a time budget (``>`` marks a run it cut short);
* the SMT task planner against Fast Downward inside the loop.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "config" / "domains"
PDDL = DOMAINS / "grid-blocksworld" / "domain.pddl"
OURS = DOMAINS / "blocks" / "semantics.py"
LEGACY = DOMAINS / "legacy" / "tm-blocks.py"
SUSSMAN = (
    DOMAINS / "sussman" / "sussman-start.robray",
    DOMAINS / "sussman" / "sussman-goal.robray",
)
C_ASIDE = "(= (POSITION block_a) block_b)"


def blocks(n: int) -> tuple[Path, Path]:
    return (
        DOMAINS / "blocks" / f"blocks-{n}-start.robray",
        DOMAINS / "blocks" / f"blocks-{n}-goal.robray",
    )


# --- one problem, in its own process ------------------------------------------------------


def worker(spec: dict) -> dict:
    import resource

    from tmkit.tmp import ConstraintMode, TmpOptions
    from tmkit.tmp import plan as plan_run
    from tmkit.tmp.inputs import load_inputs, sort_inputs

    files = sort_inputs([spec["start"], PDDL, spec["semantics"]])
    problem = load_inputs(
        files, goal_scenes=[spec["goal"]] if spec["goal"] else [], goal_facts=spec["facts"]
    )
    runs = []
    for seed in spec["seeds"]:
        options = TmpOptions(
            seed=seed,
            task_planner=spec["planner"],
            constraint=ConstraintMode.named(spec["constraint"]),
            max_steps=spec["steps"],
            time_budget=spec["budget"],
        )
        wall, cpu = time.perf_counter(), time.process_time()
        result = plan_run(problem, options)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        s = result.statistics
        runs.append(
            {
                "seed": seed,
                "outcome": result.outcome.value,
                "wall": wall,
                "cpu": cpu,
                "task": s.task_time,
                "motion": s.motion_time,
                "verify": s.verify_time,
                "plans": s.task_plans,
                "tried": s.refinements_tried,
                "failed": s.refinements_failed,
                "cached": s.cache_hits,
                "actions": len(result.plan.steps) if result.plan else 0,
            }
        )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"runs": runs, "peak": peak}


def measure(**spec: object) -> dict:
    spec = {
        "goal": "",
        "facts": [],
        "planner": "smt",
        "constraint": "informed",
        "steps": 16,
        "budget": None,
        "semantics": str(OURS),
        **spec,
    }
    spec = {k: (str(v) if isinstance(v, Path) else v) for k, v in spec.items()}
    done = subprocess.run(
        [sys.executable, __file__, "--worker", json.dumps(spec)],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    if done.returncode != 0:
        raise RuntimeError(f"worker failed: {spec}\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


# --- tables --------------------------------------------------------------------------------


def median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def found(runs: list[dict]) -> str:
    ok = sum(r["outcome"] == "success" for r in runs)
    return f"{ok}/{len(runs)}"


def mib(value: int) -> str:
    return f"{value / 2**20:.0f} MiB"


def row(name: str, result: dict) -> str:
    runs = result["runs"]
    total = median(runs, "task") + median(runs, "motion") + median(runs, "verify")
    share = (lambda k: 100.0 * median(runs, k) / total) if total else (lambda k: 0.0)
    return (
        f"| {name} | {found(runs)} | {median(runs, 'wall'):.2f} "
        f"| {max(r['wall'] for r in runs):.2f} "
        f"| {median(runs, 'cpu'):.2f} | {share('task'):.0f} % | {share('motion'):.0f} % "
        f"| {share('verify'):.0f} % | {median(runs, 'actions'):.0f} | {median(runs, 'plans'):.0f} "
        f"| {median(runs, 'failed'):.0f} | {median(runs, 'cached'):.0f} | {mib(result['peak'])} |"
    )


HEADER = (
    "| problem | found | median s | max s | median CPU s | task | motion | verify "
    "| actions | task plans | failed | cached | peak memory |\n|" + "---|" * 13
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="every size, more seeds")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(json.loads(args.worker))))
        return 0
    full = args.full
    began = time.monotonic()
    goals: list[tuple[str, str, str, str]] = []
    cmd = "python bench/bench_tmp.py" + (" --full" if full else "")

    print("## Task–motion planning on the Baxter\n")
    print(HEADER)
    sussman = measure(start=SUSSMAN[0], goal=SUSSMAN[1], seeds=list(range(1, 11)), steps=10)
    print(row("Sussman (10 seeds)", sussman))
    goals.append(
        (
            "Sussman on Baxter, median of 10 seeds",
            "≤ 2 s",
            f"{median(sussman['runs'], 'wall'):.2f} s",
            cmd,
        )
    )
    sizes = range(3, 9) if full else (3, 6)
    seeds = [1, 2, 3] if full else [1]
    six = None
    for n in sizes:
        result = measure(start=blocks(n)[0], goal=blocks(n)[1], seeds=seeds)
        print(row(f"blocks N = {n} ({len(seeds)} seed{'s' if len(seeds) > 1 else ''})", result))
        six = result if n == 6 else six
    if six is not None:
        goals.append(
            (
                "blocks N = 6 on Baxter, median",
                "≤ 15 s",
                f"{median(six['runs'], 'wall'):.2f} s",
                cmd,
            )
        )

    print("\n## Constraints after a refinement failure (the original's self-comparison)\n")
    print("block_c put anywhere, block_a on block_b (a free choice of cell), from the")
    print("Sussman start.\n")
    print(HEADER)
    budget = 300.0 if full else 120.0
    cases = [("original-style script, every cell", LEGACY)]
    if full:
        cases.append(("our semantics, reachable cells", OURS))
    for label, semantics in cases:
        times = {}
        for mode in ("informed", "collision", "plan"):
            result = measure(
                start=SUSSMAN[0],
                facts=[C_ASIDE],
                semantics=semantics,
                constraint=mode,
                seeds=seeds,
                steps=10,
                budget=budget if mode == "plan" else None,
            )
            runs = result["runs"]
            cut = any(r["outcome"] != "success" for r in runs)
            times[mode] = (median(runs, "wall"), cut)
            print(row(f"{label}: {mode}", result))
        ratio = times["plan"][0] / times["informed"][0]
        goals.append(
            (
                f"naive / informed time, {label}",
                "4× in the original's abstract",
                f"{'>' if times['plan'][1] else ''}{ratio:.1f}×",
                cmd,
            )
        )

    print("\n## The task planner inside the loop\n")
    print(HEADER)
    problems = [
        ("Sussman", SUSSMAN, [], OURS),
        ("c-aside, original-style", (SUSSMAN[0], ""), [C_ASIDE], LEGACY),
    ]
    if full:
        problems.append(("blocks N = 6", blocks(6), [], OURS))
    for label, (start, goal), facts, semantics in problems:
        for planner in ("smt", "fast-downward"):
            result = measure(
                start=start,
                goal=goal,
                facts=facts,
                semantics=semantics,
                planner=planner,
                seeds=seeds,
                steps=16,
            )
            print(row(f"{label}: {planner}", result))

    print("\n## Goals\n")
    print("| figure | goal | measured | command |")
    print("|---|---|---|---|")
    for figure, goal, measured, command in goals:
        print(f"| {figure} | {goal} | {measured} | `{command}` |")
    print(f"\n(benchmark ran {time.monotonic() - began:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
