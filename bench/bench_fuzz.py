"""Fuzzing every parser at length: inputs per second, inputs run, the slowest input and the
failures of each (the property of test/fuzz/harness.py: only the layer's own error, with
file/line/column, and at most 1 s per input).

The inputs are those of the fuzz tests (test/fuzz/test_fuzz_<parser>.py), drawn by
hypothesis without shrinking; a failure does not stop the run: failures are grouped by
what broke, counted, and the first input of each group is written to --failures DIR.

Usage: python bench/bench_fuzz.py [--quick] [--count N] [--only NAME ...] [--seed S]
(--quick: 300 inputs per parser; default 100000). Times per input are CPU times of
this process (the property's limit); the wall-clock maximum is shown beside them.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from fuzz.harness import (  # noqa: E402 (after the sys.path line)
    TIME_LIMIT,
    Outcome,
    Target,
    Workspace,
    check_twice_if_slow,
)
from fuzz.strategies import FuzzCase  # noqa: E402 (after the sys.path line)
from hypothesis import HealthCheck, Phase, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

PARSERS = ("scene", "urdf", "pddl", "plan", "launch", "demo", "registry", "compiled", "mcap")
QUICK_COUNT = 300
FULL_COUNT = 100_000


@dataclass
class Tally:
    """What a run of one parser found."""

    count: int = 0
    seconds: float = 0.0
    slowest: float = 0.0  # s of CPU time
    slowest_how: str = ""
    slowest_wall: float = 0.0
    errors: int = 0  # inputs rejected with the layer's error (the property held)
    failures: dict[str, list[FuzzCase]] = field(default_factory=dict)

    def add(self, case: FuzzCase, outcome: Outcome) -> None:
        self.count += 1
        self.seconds += outcome.seconds
        if outcome.seconds > self.slowest:
            self.slowest, self.slowest_how = outcome.seconds, case.how
        self.slowest_wall = max(self.slowest_wall, outcome.wall)
        problem = outcome.problem
        self.errors += outcome.error is not None and problem is None
        if problem is not None:
            key = re.sub(r"'[^']*'|\"[^\"]*\"", "'...'", problem)
            key = re.sub(r"\d+(\.\d+)?", "N", key)[:120]
            self.failures.setdefault(key, []).append(case)


def run(target: Target, workspace: Workspace, count: int, run_seed: int) -> tuple[Tally, float]:
    tally = Tally()
    strategy = target.cases(workspace)
    started = time.perf_counter()

    @seed(run_seed)
    @settings(
        max_examples=count,
        deadline=None,
        database=None,
        phases=[Phase.generate],
        suppress_health_check=list(HealthCheck),
    )
    @given(st.data())
    def body(data: st.DataObject) -> None:
        case = data.draw(strategy)
        outcome = check_twice_if_slow(target, workspace, case)
        tally.add(case, outcome)
        if tally.count % 10_000 == 0:
            rate = tally.count / (time.perf_counter() - started)
            print(f"[fuzz]   {tally.count} inputs ({rate:.0f}/s)", file=sys.stderr, flush=True)

    body()
    return tally, time.perf_counter() - started


def save_failures(name: str, tally: Tally, directory: Path) -> None:
    for n, (problem, cases) in enumerate(sorted(tally.failures.items())):
        case = cases[0]
        folder = directory / name.replace(" ", "_") / f"{n:02d}"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "problem.txt").write_text(
            f"{problem}\n{len(cases)} inputs\nentry: {case.entry}\nhow: {case.how}\n"
        )
        for file_name, data in case.files:
            (folder / Path(file_name).name).write_bytes(data)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_COUNT} inputs per parser")
    parser.add_argument("--count", type=int, default=None, help="inputs per parser")
    parser.add_argument("--only", nargs="*", default=None, choices=PARSERS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--failures", type=Path, default=ROOT / "out" / "fuzz-failures")
    args = parser.parse_args()
    count = args.count or (QUICK_COUNT if args.quick else FULL_COUNT)
    names = args.only or PARSERS
    workspace = Workspace()
    rows = []
    total_failures = 0
    try:
        for name in names:
            target: Target = importlib.import_module(f"fuzz.test_fuzz_{name}").TARGET
            print(f"[fuzz] {target.name}: {count} inputs", file=sys.stderr, flush=True)
            tally, wall = run(target, workspace, count, args.seed)
            failed = sum(len(c) for c in tally.failures.values())
            total_failures += failed
            if tally.failures:
                save_failures(name, tally, args.failures)
            rows.append((target.name, tally, wall, failed))
            for problem, cases in sorted(tally.failures.items()):
                print(f"[fuzz]   {len(cases)} x {problem}", file=sys.stderr, flush=True)
    finally:
        workspace.close()
    print("## Parser fuzzing\n")
    print(f"{count} generated inputs per parser (seed {args.seed}); goal: 0 failures, <= 1 s each.")
    print()
    columns = ("parser", "inputs", "inputs/s", "rejected with the layer's error")
    columns += ("max CPU s/input", "max wall s/input", "slowest input", "failures")
    print("| " + " | ".join(columns) + " |")
    print("|---" * len(columns) + "|")
    for name, tally, wall, failed in rows:
        rate = tally.count / wall if wall else 0.0
        print(
            f"| {name} | {tally.count} | {rate:.0f} | {tally.errors} | {tally.slowest:.3f} | "
            f"{tally.slowest_wall:.3f} | {tally.slowest_how[:50]} | {failed} |"
        )
    print()
    print("| figure | goal | measured | met |")
    print("|---|---|---|---|")
    for name, tally, _, failed in rows:
        inputs_goal = f">= {FULL_COUNT}" if count >= FULL_COUNT else "—"
        print(f"| {name}: inputs | {inputs_goal} | {tally.count} | "
              f"{'yes' if tally.count >= FULL_COUNT else '—'} |")  # fmt: skip
        print(f"| {name}: failures | 0 | {failed} | {'yes' if not failed else 'NO'} |")
        met = "yes" if tally.slowest <= TIME_LIMIT else "NO"
        print(f"| {name}: max CPU s per input | <= {TIME_LIMIT:g} | {tally.slowest:.3f} | {met} |")
    if total_failures:
        print(f"\nFailing inputs (first of each kind): {args.failures}")
    return 1 if total_failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
