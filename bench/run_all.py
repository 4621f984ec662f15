"""Run every benchmark under bench/ and write one report: bench/results/report.md.

Each ``bench/bench_*.py`` prints its figures as a Markdown table (figure, goal,
measured, and the ratio to a reference where there is one). This runs them one after
the other (the machine has two cores: running them together would disturb the
timings), keeps each one's output, and writes the report with the machine, the date,
the commit, and every benchmark's table, so the state of performance reads in one
place. A benchmark that fails is reported as failed; the others still run.

Usage: python bench/run_all.py [--only NAME ...] [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
#: Arguments that make a benchmark quick (used with --quick); the full run is the default.
#: Benchmarks not listed take ``--quick`` when their source mentions it.
QUICK_ARGS: dict[str, list[str]] = {
    "bench_recorder": ["--seconds", "10"],
}


def quick_args(script: Path) -> list[str]:
    if script.stem in QUICK_ARGS:
        return QUICK_ARGS[script.stem]
    return ["--quick"] if "--quick" in script.read_text(encoding="utf-8") else []


def table_rows(text: str) -> list[dict[str, str]]:
    """The rows of every Markdown table in ``text`` whose header names a goal, as
    {column (lower case): cell}."""
    rows: list[dict[str, str]] = []
    header: list[str] | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        if header is None:
            header = [c.lower() for c in cells]
        elif all(set(c) <= set("-: ") for c in cells):
            continue
        elif "goal" in header and len(cells) == len(header):
            rows.append(dict(zip(header, cells, strict=True)))
    return rows


def goals_table(results: list[tuple[str, str]]) -> list[str]:
    """One table of every figure that has a goal: benchmark, figure, goal, measured,
    and the ratio or status column where the benchmark gives one."""
    lines = [
        "## Goals at a glance",
        "",
        "| benchmark | figure | goal | measured | ratio / status |",
        "|---|---|---|---|---|",
    ]
    for stem, text in results:
        for row in table_rows(text):
            goal = row.get("goal", "")
            if goal in ("", "—", "-"):
                continue
            figure = row.get("figure") or next(iter(row.values()))
            measured = row.get("measured") or row.get("value") or ""
            extra = next(
                (v for k, v in row.items() if k.startswith(("ratio", "met", "status"))), ""
            )
            lines.append(f"| {stem} | {figure} | {goal} | {measured} | {extra} |")
    return [*lines, ""]


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()}: {os.cpu_count()} cores ({cpu}), Python {platform.python_version()}"


def commit() -> str:
    try:
        return subprocess.run(
            ["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", default=None, help="run only these (e.g. bench_scene)")
    parser.add_argument("--quick", action="store_true", help="shorter variants where they exist")
    parser.add_argument("--out", type=Path, default=BENCH / "results" / "report.md")
    args = parser.parse_args()
    scripts = sorted(BENCH.glob("bench_*.py"))
    if args.only:
        scripts = [s for s in scripts if s.stem in args.only]
    sections: list[str] = []
    results: list[tuple[str, str]] = []
    failures: list[str] = []
    total = time.monotonic()
    for script in scripts:
        extra = quick_args(script) if args.quick else []
        argv = [sys.executable, str(script), *extra]
        print(f"[bench] {script.stem}: {' '.join(argv[1:])}", flush=True)
        started = time.monotonic()
        result = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=False)
        seconds = time.monotonic() - started
        status = "ok" if result.returncode == 0 else f"FAILED (exit {result.returncode})"
        print(f"[bench] {script.stem}: {status} in {seconds:.0f} s", flush=True)
        body = result.stdout.strip() or "(no output)"
        results.append((script.stem, body))
        if result.returncode != 0:
            failures.append(script.stem)
            body += "\n\n```\n" + result.stderr.strip()[-4000:] + "\n```"
        sections.append(f"## {script.stem} — {status}, {seconds:.0f} s\n\n{body}\n")
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    header = [
        "# TMKit benchmark report",
        "",
        f"- date: {now}",
        f"- commit: {commit()}",
        f"- machine: {machine()}",
        f"- variant: {'quick' if args.quick else 'full'}; total {time.monotonic() - total:.0f} s",
        f"- failed: {', '.join(failures) if failures else 'none'}",
        "",
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    summary = "\n".join(goals_table(results))
    tmp.write_text("\n".join(header) + "\n" + summary + "\n" + "\n".join(sections))
    tmp.replace(args.out)
    print(f"[bench] report: {args.out}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
