"""The task pipeline: named, timed stages with counts, after Fast Downward's translator.

parse → normalize → ground (relaxed reachability, static-fact elimination) → encode →
search. :func:`load_problem` and :func:`ground_problem` run the first stages and return
the result with its :class:`Statistics`; the planners add their own ``encode`` and
``search`` stages. A :class:`Statistics` value is what ``tmkit task`` prints and what
the planner node reports.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tmkit.task.domain_parser import parse_domain_file
from tmkit.task.ground_model import GroundTask
from tmkit.task.grounding import ground
from tmkit.task.model import Problem
from tmkit.task.normalize import normalize
from tmkit.task.problem_parser import parse_problem_file
from tmkit.task.reachability import reachable


@dataclass(frozen=True)
class Stage:
    """One stage: its name, wall time (s) and what it counted."""

    name: str
    seconds: float
    counts: Mapping[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class Statistics:
    """The stages run so far, in order (a stage may appear more than once)."""

    stages: tuple[Stage, ...] = ()

    def __add__(self, other: Statistics) -> Statistics:
        return Statistics(self.stages + other.stages)

    def seconds(self, name: str) -> float:
        return sum(s.seconds for s in self.stages if s.name == name)

    @property
    def total_seconds(self) -> float:
        return sum(s.seconds for s in self.stages)

    def counts(self) -> dict[str, int]:
        """Every count, later stages overriding earlier ones of the same name."""
        merged: dict[str, int] = {}
        for stage in self.stages:
            merged.update(stage.counts)
        return merged

    def merged(self) -> Statistics:
        """One stage per name (times summed, counts of the last one), first-seen order."""
        order: dict[str, Stage] = {}
        for stage in self.stages:
            if stage.name in order:
                before = order[stage.name]
                order[stage.name] = Stage(
                    stage.name, before.seconds + stage.seconds, {**before.counts, **stage.counts}
                )
            else:
                order[stage.name] = stage
        return Statistics(tuple(order.values()))

    def lines(self) -> list[str]:
        """Human-readable lines: ``ground  0.012 s  actions=220 atoms=131``."""
        out = []
        for stage in self.merged().stages:
            counts = " ".join(f"{k}={v}" for k, v in stage.counts.items())
            out.append(f"{stage.name:<10} {stage.seconds * 1e3:9.1f} ms  {counts}".rstrip())
        return out


class StageClock:
    """Collects :class:`Stage` entries for one call (a local, not shared, builder)."""

    def __init__(self) -> None:
        self._stages: list[Stage] = []

    @contextmanager
    def stage(self, name: str, counts: dict[str, int] | None = None) -> Iterator[dict[str, int]]:
        """Time the block; the yielded dict collects its counts."""
        collected: dict[str, int] = {} if counts is None else counts
        start = time.perf_counter()
        try:
            yield collected
        finally:
            self._stages.append(Stage(name, time.perf_counter() - start, dict(collected)))

    def add(self, stages: Iterable[Stage]) -> None:
        self._stages.extend(stages)

    def statistics(self) -> Statistics:
        return Statistics(tuple(self._stages))


def load_problem(domain_file: str | Path, problem_file: str | Path) -> tuple[Problem, Statistics]:
    """Parse a domain and a problem file (the ``parse`` stage)."""
    clock = StageClock()
    with clock.stage("parse") as counts:
        domain = parse_domain_file(domain_file)
        problem = parse_problem_file(problem_file, domain)
        counts.update(
            schemas=len(domain.actions),
            derived_rules=len(domain.derived),
            objects=len(problem.objects),
            init_facts=len(problem.init_atoms) + len(problem.init_values),
        )
    return problem, clock.statistics()


def ground_problem(problem: Problem) -> tuple[GroundTask, Statistics]:
    """Normalize and ground a problem (the ``normalize`` and ``ground`` stages)."""
    clock = StageClock()
    with clock.stage("normalize") as counts:
        normal = normalize(problem)
        counts.update(
            static_predicates=len(normal.static_predicates),
            effects=sum(len(a.effects) for a in normal.actions),
        )
    with clock.stage("ground") as counts:
        reached = reachable(normal)
        task, grounding = ground(normal, reached)
        counts.update(asdict(grounding))
    return task, clock.statistics()
