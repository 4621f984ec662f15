"""``tmkit task DOMAIN PROBLEM``: plan a PDDL task and print the plans.

Prints, for each plan, its steps as plan-file ``a`` lines and in IPC form, the horizon,
then the grounded sizes and the time of each stage. ``--alternates N`` asks for ``N``
more plans, each different from those before (the previous plan is forbidden
permanently). Lines that are not plan lines start with ``#`` (a plan-file comment).

Exit status: 0 when a plan was found, 3 when none was (no plan within ``--max-steps``,
unsolvable, timed out), 1 on bad input (the message names file, line and column).
"""

from __future__ import annotations

import argparse
import time

NO_PLAN = 3


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "task",
        help="plan a PDDL task (SMT or Fast Downward) and print the plans",
        description="Parse and ground a PDDL domain and problem, plan, and print the "
        "plans as plan-file 'a' lines and in IPC form, with the horizon, the grounded "
        "sizes and the time of each stage.",
    )
    parser.add_argument("domain", metavar="DOMAIN", help="the PDDL domain file")
    parser.add_argument("problem", metavar="PROBLEM", help="the PDDL problem file")
    parser.add_argument(
        "--alternates", type=int, default=0, metavar="N", help="also print N alternate plans"
    )
    parser.add_argument(
        "--encoding",
        choices=("sequential", "parallel"),
        default="parallel",
        help="the SMT encoding: one action a step (optimal length) or several (faster)",
    )
    parser.add_argument(
        "--max-steps", type=int, default=64, metavar="N", help="the largest horizon (default 64)"
    )
    parser.add_argument(
        "--planner",
        choices=("smt", "fast-downward"),
        default="smt",
        help="the task planner (default smt)",
    )
    parser.add_argument(
        "--search",
        default="lama-first",
        metavar="CONFIG",
        help="Fast Downward alias or --search string (default lama-first)",
    )
    parser.add_argument(
        "--time-budget",
        type=float,
        default=None,
        metavar="SECONDS",
        help="time for each plan (default: unlimited)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from tmkit.task.errors import TaskError
    from tmkit.task.pipeline import load_problem
    from tmkit.task.planner import PlannerOptions, planner_named
    from tmkit.task.plans import PlanStatus

    if args.alternates < 0:
        raise TaskError(f"--alternates must be at least 0, got {args.alternates}")
    if args.max_steps < 0:
        raise TaskError(f"--max-steps must be at least 0, got {args.max_steps}")
    if args.time_budget is not None and args.time_budget <= 0:
        raise TaskError(f"--time-budget must be positive, got {args.time_budget}")
    started = time.perf_counter()
    problem, parse_stats = load_problem(args.domain, args.problem)
    options = PlannerOptions(
        max_steps=args.max_steps,
        time_budget=args.time_budget,
        encoding=args.encoding,
        search=args.search,
    )
    session = planner_named(args.planner).start(problem, options)
    domain = problem.domain
    method = (
        f"{args.planner}, {args.encoding} encoding"
        if args.planner == "smt"
        else f"fast-downward, {args.search}"
    )
    names = f"domain {domain.spell(domain.name)}, problem {problem.spell(problem.name)}"
    print(f"# task: {names} ({method})")
    found = 0
    try:
        for index in range(args.alternates + 1):
            result = session.next_plan()
            if result.status is not PlanStatus.FOUND or result.plan is None:
                which = "alternate plan" if index else "plan"
                print(f"# no {which}: {result.status.value}: {result.message}")
                break
            found += 1
            plan = result.plan
            title = "plan" if index == 0 else f"alternate plan {index}"
            print(
                f"# {title}: {len(plan)} steps, horizon {result.horizon}, "
                f"{result.seconds * 1e3:.1f} ms"
            )
            for line in plan.plan_lines():
                print(line)
            print("# IPC form:")
            for line in plan.ipc_text().splitlines():
                print(f"# {line}")
        stats = parse_stats + session.statistics
    finally:
        session.close()
    count = stats.counts().get
    print(
        f"# grounded: {count('actions', 0)} actions, {count('atoms', 0)} boolean fluents, "
        f"{count('fluents', 0)} object fluents, {count('derived_atoms', 0)} derived atoms "
        f"({count('reachable_bindings', 0)} reachable of {count('candidate_bindings', 0)} "
        "candidate bindings)"
    )
    print("# stages:")
    for line in stats.lines():
        print(f"#   {line}")
    print(f"# total {(time.perf_counter() - started) * 1e3:.1f} ms")
    return 0 if found else NO_PLAN
