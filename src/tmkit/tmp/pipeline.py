"""A planning run as a pipeline of named, timed stages, in Fast Downward's manner.

    setup   check the start (joint limits, collisions) and the options
    facts   the task problem from the scenes, through the semantics
    ground  normalize and ground it, and start the task planner's session
    loop    the task–motion loop (:mod:`tmkit.tmp.loop`): task planning, refinement,
            and the verification of each candidate plan
    verify  (the share of the loop spent verifying plans)

:func:`plan` runs them and returns a :class:`~tmkit.tmp.outcome.TmpResult` whose
statistics list the stages with their counts (the task layer's own stages follow as
``task:normalize``, ``task:ground``, ``task:encode``, ``task:search``, ...). Bad input
raises a :class:`~tmkit.errors.TmkitError` (the semantics' errors included); the normal
ways a run ends are outcomes.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from tmkit.motion import CancelToken, MotionPlanner
from tmkit.semantics.facts import task_problem
from tmkit.task.pipeline import Stage, StageClock, Statistics
from tmkit.task.planner import PlannerOptions, planner_named
from tmkit.tmp.assemble import assemble
from tmkit.tmp.errors import TmpError
from tmkit.tmp.loop import TaskMotionLoop
from tmkit.tmp.options import TmpOptions
from tmkit.tmp.outcome import Outcome, TmpResult
from tmkit.tmp.problem import TmpProblem
from tmkit.tmp.progress import Phase, Progress, ProgressSink, ignore
from tmkit.tmp.statistics import Counters

#: Start values may be this far outside the joint limits (rad or m): a measured start
#: has noise, and a joint held against its stop reads beyond it (the simulated Baxter's
#: fingers, pushed by a block, read up to 0.2 mm past their limit).
START_LIMIT_TOLERANCE = 2e-3


def start_problem(problem: TmpProblem, planner: MotionPlanner) -> str | None:
    """Why the start cannot be planned from (``None`` when it can)."""
    scene, config = problem.start_scene, problem.start_config
    table = scene.variables
    if config.table != table:
        raise TmpError(
            "the start configuration is not one of the start scene's",
            expected=f"values for: {', '.join(table.names)}",
        )
    outside = [
        f"{v.name} = {value:.6g} (limits [{v.lower:.6g}, {v.upper:.6g}])"
        for v, value in zip(table.variables, config.vector, strict=True)
        if not v.lower - START_LIMIT_TOLERANCE <= value <= v.upper + START_LIMIT_TOLERANCE
    ]
    if outside:
        return "the start is outside the joint limits: " + "; ".join(outside[:4])
    checker = planner.models.models(scene).checker
    if checker.in_collision(config.vector):
        pairs = checker.colliding_pairs(config.vector)
        shown = ", ".join(f"{a}–{b}" for a, b in pairs[:6])
        return f"the start is in collision: {shown}"
    return None


def within_limits(problem: TmpProblem) -> TmpProblem:
    """``problem`` with its start moved into the joint limits: a measured start may be up
    to :data:`START_LIMIT_TOLERANCE` outside them, and the motion planners and
    the plan verification, which allow no such slack, must see it inside."""
    config = problem.start_config
    table = config.table
    inside = np.clip(config.vector, table.lower, table.upper)
    if np.array_equal(inside, config.vector):
        return problem
    return replace(problem, start_config=table.configuration(inside))


def plan(
    problem: TmpProblem,
    options: TmpOptions | None = None,
    *,
    cancel: CancelToken | None = None,
    progress: ProgressSink = ignore,
    motion_planner: MotionPlanner | None = None,
) -> TmpResult:
    """Plan ``problem`` (see the module docstring). ``motion_planner`` may be kept
    between runs of one thread (its model cache then carries over)."""
    chosen = options if options is not None else TmpOptions()
    token = cancel if cancel is not None else CancelToken()
    started = time.monotonic()
    clock = StageClock()
    counters = Counters()

    def finish(outcome: Outcome, message: str, **parts: object) -> TmpResult:
        stages = clock.statistics() + Statistics((Stage("verify", counters.verify_time),))
        stages = stages + task_stages
        return TmpResult(
            outcome,
            message,
            counters.freeze(time.monotonic() - started, stages),
            **parts,  # type: ignore[arg-type]
        )

    task_stages = Statistics()
    progress(Progress(Phase.SETUP))
    with clock.stage("setup"):
        planner = motion_planner if motion_planner is not None else MotionPlanner()
        invalid = start_problem(problem, planner)
    if invalid is not None:
        return finish(Outcome.INVALID_START, invalid)
    problem = within_limits(problem)
    with clock.stage("facts") as counts:
        task = task_problem(
            problem.domain,
            problem.semantics,
            problem.start_scene,
            problem.start_config,
            goal_scene=problem.goal_scene,
            goal_config=problem.goal_config,
            fact_problems=problem.fact_problems,
            goal_facts=problem.goal_facts,
            name=problem.name,
        )
        counts.update(
            objects=len(task.objects), init_facts=len(task.init_atoms) + len(task.init_values)
        )
    if token.cancelled:
        return finish(Outcome.CANCELED, "canceled", problem=task)
    with clock.stage("ground") as counts:
        session = planner_named(chosen.task_planner).start(
            task,
            PlannerOptions(max_steps=chosen.max_steps, encoding=chosen.encoding, seed=chosen.seed),
        )
        counters.ground_actions = len(session.task.actions)
        counters.ground_fluents = len(session.task.atoms) + len(session.task.fluents)
        counts.update(actions=counters.ground_actions, fluents=counters.ground_fluents)
    try:
        loop = TaskMotionLoop(
            problem,
            task,
            session,
            chosen,
            planner=planner,
            cancel=token,
            progress=progress,
            counters=counters,
            started=started,
        )
        with clock.stage("loop") as counts:
            result = loop.run()
            counts.update(
                task_plans=counters.task_plans,
                refinements=counters.refinements_tried,
                failed=counters.refinements_failed,
                cache_hits=counters.cache_hits,
            )
        task_stages = Statistics(
            tuple(Stage(f"task:{s.name}", s.seconds, s.counts) for s in session.statistics.stages)
        )
    finally:
        session.close()
    if result.outcome is not Outcome.SUCCESS:
        return finish(result.outcome, result.message, problem=task, failures=result.failures)
    tmplan = assemble(problem.start_config, result.steps, problem.header)
    return finish(
        Outcome.SUCCESS,
        result.message,
        plan=tmplan,
        task_plan=result.task_plan,
        problem=task,
        failures=result.failures,
    )
