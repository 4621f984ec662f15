"""Task planning figures: the incremental SMT planner against Fast Downward, side by side.

    source scripts/env.sh && python bench/bench_task.py [--quick] [--alternates N] [--only NAMES]

For each problem (fixed-seed generators: blocksworld 4-10 blocks, Towers of Hanoi 3-6
discs, the TMKit-style grid blocksworld with 3-6 blocks on 49 table cells, and delivery,
the domain with object fluents and derived predicates) and each planner (ours with the
parallel encoding; Fast Downward with ``lama-first`` and with an optimal configuration,
``astar(lmcut())``, or ``astar(hmax())`` where lmcut cannot read the task), one fresh
process measures:

* **first**: wall time from the PDDL text to the first plan (ours: parse, ground,
  invariants, encode, search; Fast Downward: compiling the task, then the driver
  process: translator and search);
* **alt**: the time of an alternate plan after a forbid-operator constraint (the middle
  step of the last plan, forbidden in its state, for the current horizon), which is how
  the task-motion loop asks for alternates: from adding the constraint (its encoding is
  part of the cost) to the plan. Each problem's figure is its *worst* alternate, and the
  goal compares it with the first plan (``alt/first``); the mean hid one slow alternate
  among fast ones. The same ratio in process CPU time (``cpu alt/first``) is printed
  too: the machine is shared, and CPU time is what another engineer's load disturbs
  least;
* **peak RSS** of the process (Fast Downward: the largest of its processes).

Every plan is checked by the validator. The ratios are ours / Fast Downward. The machine
is shared (2 cores): times are the best of ``--repeats`` runs (the first plan's, and each
alternate's by its position in the sequence, which is the same in every run: the planner
is deterministic); expect noise. ``--only-ours`` skips Fast Downward (the alternates'
figures only).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "config" / "domains"
#: The horizon limit: large, so that plan length never limits Fast Downward (hanoi-6
#: needs 63 moves) and only the time budget ends a search.
MAX_STEPS = 256


@dataclass(frozen=True)
class Case:
    name: str
    domain: str
    generator: str  # a function of tmkit.task.generators
    arguments: tuple[int, ...]


def cases(quick: bool) -> list[Case]:
    blocks = [6, 10] if quick else [4, 5, 6, 7, 8, 9, 10]
    discs = [4] if quick else [3, 4, 5, 6]
    grid = [4] if quick else [3, 4, 5, 6]
    packages = [2] if quick else [2, 3, 4]
    out = [Case(f"blocks-{n}", "blocksworld", "blocksworld", (n, n)) for n in blocks]
    out += [Case(f"hanoi-{n}", "hanoi", "hanoi", (n,)) for n in discs]
    out += [Case(f"grid-{n}", "grid-blocksworld", "grid_blocksworld", (n, n)) for n in grid]
    out += [Case(f"delivery-{n}", "delivery", "delivery", (n, n)) for n in packages]
    return out


# --- one measurement, in its own process -------------------------------------------------


def worker(spec: dict[str, object]) -> dict[str, object]:
    from tmkit.task import generators
    from tmkit.task.constraints import Scope, forbid_step
    from tmkit.task.domain_parser import parse_domain
    from tmkit.task.errors import TaskError
    from tmkit.task.planner import PlannerOptions, planner_named
    from tmkit.task.plans import PlanStatus
    from tmkit.task.problem_parser import parse_problem
    from tmkit.task.validator import validate

    domain_text = (DOMAINS / str(spec["domain"]) / "domain.pddl").read_text()
    arguments = [int(a) for a in spec["arguments"]]  # type: ignore[attr-defined]
    problem_text = getattr(generators, str(spec["generator"]))(*arguments)
    planner = str(spec["planner"])
    options = PlannerOptions(
        max_steps=MAX_STEPS,
        encoding="parallel",
        search=str(spec.get("search", "lama-first")),
        time_budget=float(spec["budget"]),
    )
    if planner == "smt":
        import z3  # noqa: F401  (imported before the clock starts, as a library would be)
    started = time.perf_counter()
    started_cpu = time.process_time()
    try:
        problem = parse_problem(
            problem_text, "problem.pddl", parse_domain(domain_text, "domain.pddl")
        )
        session = planner_named(planner).start(problem, options)
        result = session.next_plan()
    except TaskError as error:
        return {"error": str(error).splitlines()[0]}
    first = time.perf_counter() - started
    first_cpu = time.process_time() - started_cpu
    if result.plan is None:
        return {"error": result.status.value}
    plans = [result.plan]
    if not validate(problem, result.plan).valid:
        return {"error": "invalid plan"}
    counts = result.statistics.counts()
    alternates: list[float] = []
    alternates_cpu: list[float] = []
    alternate_error = ""
    for _ in range(int(spec["alternates"])):
        last = plans[-1]
        begin = time.perf_counter()
        begin_cpu = time.process_time()
        try:
            session.add_constraint(forbid_step(last, len(last) // 2), Scope.HORIZON)
            again = session.next_plan()
        except TaskError as error:
            alternate_error = str(error).splitlines()[0]
            break
        if again.status is not PlanStatus.FOUND or again.plan is None:
            alternate_error = again.status.value
            break
        alternates.append(time.perf_counter() - begin)
        alternates_cpu.append(time.process_time() - begin_cpu)
        if not validate(problem, again.plan).valid:
            return {"error": "invalid alternate plan"}
        plans.append(again.plan)
    session.close()
    return {
        "first": first,
        "first_cpu": first_cpu,
        "alternates": alternates,
        "alternates_cpu": alternates_cpu,
        "horizons": [p.horizon for p in plans],
        "alternate_error": alternate_error,
        "length": len(plans[0]),
        "horizon": result.horizon,
        "actions": counts.get("actions", 0),
        "ground": result.statistics.seconds("ground"),
    }


def measure(spec: dict[str, object], timeout: float) -> dict[str, object]:
    """Run :func:`worker` in a fresh process (it reports its own peak RSS and that of
    its children, i.e. the Fast Downward processes)."""
    command = [sys.executable, __file__, "--worker", json.dumps(spec)]
    with subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as process:
        deadline = time.monotonic() + timeout
        while process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        if process.poll() is None:
            process.kill()
            process.wait()
            return {"error": f"over {timeout:g} s"}
        stdout, stderr = process.communicate()
    try:
        result: dict[str, object] = json.loads(stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"error": (stderr.strip().splitlines() or ["no output"])[-1][:80]}
    return result


def run_worker(argument: str) -> None:
    import resource

    result = worker(json.loads(argument))
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    result["rss_mb"] = own / 1024
    result["child_rss_mb"] = children / 1024
    print(json.dumps(result))


# --- the table ---------------------------------------------------------------------------


def best(runs: list[dict[str, object]]) -> dict[str, object]:
    """The best of repeated runs: the fastest first plan, and each alternate at its best
    over the runs that reached it (the sequence of alternates is the same in every run)."""
    good = [r for r in runs if "error" not in r]
    if not good:
        return runs[0]
    chosen = dict(min(good, key=lambda r: float(r["first"])))  # type: ignore[arg-type]
    for key in ("first_cpu",):
        chosen[key] = min(float(r.get(key, r["first"])) for r in good)  # type: ignore[arg-type]
    for key in ("alternates", "alternates_cpu"):
        series = [list(r.get(key) or []) for r in good]  # type: ignore[call-overload]
        length = max(len(a) for a in series)
        chosen[key] = [min(a[i] for a in series if len(a) > i) for i in range(length)]
    return chosen


def seconds(value: float | None) -> str:
    return "—" if value is None else (f"{value * 1e3:.0f} ms" if value < 10 else f"{value:.1f} s")


def first_of(run: dict[str, object]) -> float | None:
    return None if "error" in run else float(run["first"])  # type: ignore[arg-type]


def alt_of(run: dict[str, object], key: str = "alternates") -> float | None:
    """The worst (slowest) alternate of a run."""
    values = run.get(key) or []
    return max(values) if values else None  # type: ignore[type-var, arg-type]


def cpu_ratio(run: dict[str, object]) -> float | None:
    """The worst alternate over the first plan, in process CPU time."""
    worst = alt_of(run, "alternates_cpu")
    first = run.get("first_cpu")
    if worst is None or first is None or float(first) <= 0:  # type: ignore[arg-type]
        return None
    return worst / float(first)  # type: ignore[arg-type]


def worst_ratio(ours: float | None, theirs: float | None) -> float:
    """ours / theirs, infinite when we found no plan, 0 when only they failed."""
    if ours is None:
        return float("inf")
    return 0.0 if theirs is None or theirs <= 0 else ours / theirs


def ratio(ours: float | None, theirs: float | None) -> str:
    if ours is None or theirs is None or theirs <= 0:
        return "—"
    value = ours / theirs
    return f"{value:.2f}" if value >= 0.1 else f"{value:.2g}"


def memory(run: dict[str, object], planner: str) -> str:
    if "error" in run:
        return "—"
    own = float(run.get("rss_mb", 0))  # type: ignore[arg-type]
    child = float(run.get("child_rss_mb", 0))  # type: ignore[arg-type]
    return f"{own:.0f}" if planner == "smt" else f"{max(child, 0):.0f}"


def horizons(run: dict[str, object]) -> str:
    """The horizon of the first plan and of each alternate: ``8→9→10``."""
    values = run.get("horizons") or []
    return "→".join(str(h) for h in values) if values else "—"  # type: ignore[attr-defined]


def note(run: dict[str, object]) -> str:
    if "error" in run:
        return "" if run["error"] == "not run" else str(run["error"])
    return str(run.get("alternate_error") or "")


def sussman_grounding() -> float:
    """Seconds to normalize and ground the Baxter Sussman grid task (best of 5)."""
    from tmkit.task.pipeline import ground_problem, load_problem

    folder = DOMAINS / "grid-blocksworld"
    problem, _ = load_problem(folder / "domain.pddl", folder / "sussman.pddl")
    times = []
    for _ in range(5):
        _, stats = ground_problem(problem)
        times.append(stats.seconds("normalize") + stats.seconds("ground"))
    return min(times)


def cancel_latency(planner_name: str, repeats: int = 5) -> float:
    """Worst seconds from cancel() (another thread) to the search's end, over ``repeats``
    cancels of a hard blocksworld search."""
    import threading

    from tmkit.task import generators
    from tmkit.task.domain_parser import parse_domain_file
    from tmkit.task.planner import PlannerOptions, planner_named
    from tmkit.task.problem_parser import parse_problem

    domain = parse_domain_file(DOMAINS / "blocksworld" / "domain.pddl")
    problem = parse_problem(generators.blocksworld(14, 3), "hard.pddl", domain)
    options = (
        PlannerOptions(encoding="sequential")
        if planner_name == "smt"
        else PlannerOptions(search="astar(blind())")
    )
    worst = 0.0
    for _ in range(repeats):
        session = planner_named(planner_name).start(problem, options)
        worker = threading.Thread(target=session.next_plan)
        worker.start()
        time.sleep(0.5)
        canceled = time.perf_counter()
        session.cancel()
        worker.join(10.0)
        worst = max(worst, time.perf_counter() - canceled)
    return worst


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer problems (well under a minute)")
    parser.add_argument(
        "--alternates", type=int, default=None, help="alternates a problem (3; quick 2)"
    )
    parser.add_argument("--repeats", type=int, default=None, help="runs per measurement (best)")
    parser.add_argument("--budget", type=float, default=None, help="time budget a plan, s")
    parser.add_argument(
        "--only-ours", action="store_true", help="skip Fast Downward (the alternates' figures)"
    )
    parser.add_argument(
        "--only", default="", help="comma-separated problems to run (e.g. hanoi-4,delivery-4)"
    )
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        run_worker(args.worker)
        return 0
    repeats = args.repeats or (1 if args.quick else 3)
    budget = args.budget or (20.0 if args.quick else 60.0)
    args.alternates = args.alternates if args.alternates is not None else (2 if args.quick else 3)
    optimal = "astar(lmcut())"
    planners = [
        ("smt", "smt", ""),
        ("lama", "fast-downward", "lama-first"),
        ("opt", "fast-downward", optimal),
    ]
    if args.only_ours:
        planners = planners[:1]
    rows = []
    started = time.perf_counter()
    selected = [c for c in cases(args.quick) if not args.only or c.name in args.only.split(",")]
    if not selected:
        names = ", ".join(c.name for c in cases(args.quick))
        parser.error(f"--only {args.only!r} names no problem; valid names: {names}")
    for case in selected:
        found: dict[str, dict[str, object]] = {
            label: {"error": "not run"} for label in ("lama", "opt")
        }
        for label, planner, search in planners:
            search_used = search
            if label == "opt" and case.domain == "delivery":
                search_used = "astar(hmax())"  # lmcut reads no derived predicates
            spec = {
                "domain": case.domain,
                "generator": case.generator,
                "arguments": list(case.arguments),
                "planner": planner,
                "search": search_used,
                "alternates": args.alternates,
                "budget": budget,
            }
            found[label] = best(
                [measure(spec, budget * (args.alternates + 2)) for _ in range(repeats)]
            )
            found[label]["search"] = search_used
        rows.append((case, found))
        print(
            f"  {case.name}: done ({time.perf_counter() - started:.0f} s)",
            file=sys.stderr,
            flush=True,
        )

    print("## Task planning: SMT (parallel encoding) against Fast Downward\n")
    print(
        "| problem | ground actions | plan length ours/lama/opt | ours first "
        "| ours alt (worst) | alt/first | cpu alt/first | horizons "
        "| lama first | lama alt | opt first | opt alt | ours/lama first | ours/opt first "
        "| ours/lama alt | peak RSS MB ours/lama/opt | notes |"
    )
    print("|" + "---|" * 17)
    for case, found in rows:
        smt, lama, opt = found["smt"], found["lama"], found["opt"]
        lengths = "/".join(str(r.get("length", "—")) for r in (smt, lama, opt))
        notes = "; ".join(
            f"{label}: {note(r)}"
            for label, r in (("ours", smt), ("lama", lama), ("opt", opt))
            if note(r)
        )
        if opt.get("search", optimal) != optimal:
            notes = "; ".join(filter(None, [notes, f"opt = {opt.get('search')}"]))
        print(
            f"| {case.name} | {smt.get('actions', '—')} | {lengths} | {seconds(first_of(smt))} "
            f"| {seconds(alt_of(smt))} | {ratio(alt_of(smt), first_of(smt))} "
            f"| {ratio(cpu_ratio(smt), 1.0)} | {horizons(smt)} "
            f"| {seconds(first_of(lama))} | {seconds(alt_of(lama))} | {seconds(first_of(opt))} "
            f"| {seconds(alt_of(opt))} | {ratio(first_of(smt), first_of(lama))} "
            f"| {ratio(first_of(smt), first_of(opt))} | {ratio(alt_of(smt), alt_of(lama))} "
            f"| {memory(smt, 'smt')}/{memory(lama, 'fd')}/{memory(opt, 'fd')} | {notes} |"
        )

    print("\n## Goals\n")
    print("| figure | goal | measured | command |")
    print("|---|---|---|---|")
    command = "python bench/bench_task.py" + (" --quick" if args.quick else "")
    command += " --only-ours" if args.only_ours else ""
    blocks = [(c, f) for c, f in rows if c.domain == "blocksworld"]
    sizes = f"blocks {blocks[0][0].name[7:]}-{blocks[-1][0].name[7:]}" if blocks else "blocks"
    for label, reference in (("FD lama-first", "lama"), (f"FD {optimal}", "opt")):
        if args.only_ours:
            break
        ratios = [worst_ratio(first_of(f["smt"]), first_of(f[reference])) for _, f in blocks]
        print(
            f"| time to first plan, {sizes}, ours / {label} (worst) | ≤ 1× "
            f"| {max(ratios, default=float('nan')):.2f}× | {command} |"
        )
    for label, values in (
        ("", [(worst_ratio(alt_of(f["smt"]), first_of(f["smt"])), c.name) for c, f in rows]),
        (" in CPU time", [(cpu_ratio(f["smt"]) or float("inf"), c.name) for c, f in rows]),
    ):
        values.sort()
        if values:
            worst, name = values[-1]
            median = values[len(values) // 2][0]
            print(
                "| worst alternate plan after a forbid-operator constraint / first plan"
                f"{label}, ours (worst problem) | ≤ 0.2× | {worst:.2f}× ({name}; median "
                f"{median:.2f}×) | {command} |"
            )
    print(
        "| grounding TMKit's Baxter Sussman task (3 blocks, 49 cells, 4 operators) "
        f"| well under 1 s | {seconds(sussman_grounding())} | python bench/bench_task.py |"
    )
    for name in ("smt", "fast-downward"):
        print(
            f"| cancel of a running {name} search, worst of 5 (from another thread) "
            f"| ≤ 0.1 s | {seconds(cancel_latency(name))} | python bench/bench_task.py |"
        )
    print(
        f"\n(total {time.perf_counter() - started:.0f} s; best of {repeats} runs; "
        f"{args.alternates} alternates a problem; budget {budget:g} s a plan)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
