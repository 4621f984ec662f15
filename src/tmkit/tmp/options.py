"""Options of a task–motion planning run (a frozen value, checked when made).

Units: times in s. ``motion_timeout`` is the time of one motion request (the original's
``-m``, 3 s); after each growth of the task horizon it is multiplied by
``motion_timeout_growth`` (at most ``motion_timeout_max``), so operators that failed are
retried with more time. ``time_budget`` bounds the whole run (``None``: unlimited).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields, replace

from tmkit.errors import one_of
from tmkit.motion.planners.registry import DEFAULT_PLANNER, PLANNER_NAMES
from tmkit.task.planner import PLANNERS
from tmkit.tmp.errors import TmpError


class ConstraintMode(enum.Enum):
    """What the loop forbids when operator ``k`` of a task plan fails in motion.

    - ``INFORMED``: that operator in the task state before it (the original's default);
    - ``PLAN``: that whole plan (the naive baseline);
    - ``COLLISION``: that operator wherever the partial state that the semantics'
      collision function computes from the colliding frames holds (``INFORMED`` when the
      semantics have no such function or it declines).
    """

    INFORMED = "informed"
    PLAN = "plan"
    COLLISION = "collision"

    @classmethod
    def named(cls, name: str) -> ConstraintMode:
        for mode in cls:
            if mode.value == name:
                return mode
        raise TmpError(f"unknown constraint mode '{name}'", expected=one_of(m.value for m in cls))


@dataclass(frozen=True)
class TmpOptions:
    """How to plan (see the module docstring and :class:`ConstraintMode`).

    ``max_steps``: the largest task horizon (the original's ``--steps``, 10).
    ``task_planner``: ``smt`` or ``fast-downward``; ``encoding``: the SMT encoding.
    ``motion_planner``: an OMPL planner name. ``seed``: seeds every motion request (runs
    repeat exactly). ``cache``: reuse refinements of shared plan prefixes.
    ``verify``: verify each plan before returning it (never off outside tests and
    benchmarks of the loop itself).
    """

    task_planner: str = "smt"
    motion_planner: str = DEFAULT_PLANNER
    max_steps: int = 10
    motion_timeout: float = 3.0
    motion_timeout_growth: float = 1.5
    motion_timeout_max: float = 30.0
    time_budget: float | None = None
    seed: int = 1
    constraint: ConstraintMode = ConstraintMode.INFORMED
    encoding: str = "parallel"
    cache: bool = True
    cache_capacity: int = 4096
    verify: bool = True

    def __post_init__(self) -> None:
        if self.task_planner not in PLANNERS:
            raise TmpError(f"unknown task planner '{self.task_planner}'", expected=one_of(PLANNERS))
        if self.motion_planner not in PLANNER_NAMES:
            raise TmpError(
                f"unknown motion planner '{self.motion_planner}'", expected=one_of(PLANNER_NAMES)
            )
        _integer("max_steps", self.max_steps, 0)
        _integer("seed", self.seed, 0)
        _integer("cache_capacity", self.cache_capacity, 1)
        for name in ("motion_timeout", "motion_timeout_max"):
            _positive(name, getattr(self, name))
        if not (_number(self.motion_timeout_growth) and self.motion_timeout_growth >= 1.0):
            raise TmpError(
                f"motion_timeout_growth is {self.motion_timeout_growth!r}",
                expected="a number ≥ 1",
            )
        if self.time_budget is not None:
            _positive("time_budget", self.time_budget)
        if not isinstance(self.constraint, ConstraintMode):
            raise TmpError(
                f"constraint is {self.constraint!r}",
                expected=one_of(m.value for m in ConstraintMode),
            )

    def with_(self, **changes: object) -> TmpOptions:
        """A copy with ``changes`` (checked; unknown names are a :class:`TmpError`)."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise TmpError(f"unknown planning option '{unknown[0]}'", expected=one_of(known))
        return replace(self, **changes)  # type: ignore[arg-type]

    def motion_timeout_after(self, growths: int) -> float:
        """The motion timeout after the horizon grew ``growths`` times (s)."""
        grown = self.motion_timeout * self.motion_timeout_growth ** max(0, growths)
        return min(max(self.motion_timeout, self.motion_timeout_max), grown)


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _positive(name: str, value: object) -> None:
    if not (_number(value) and value > 0.0):  # type: ignore[operator]
        raise TmpError(f"{name} is {value!r}", expected="a finite number > 0")


def _integer(name: str, value: object, least: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise TmpError(f"{name} is {value!r}", expected=f"an integer ≥ {least}")
