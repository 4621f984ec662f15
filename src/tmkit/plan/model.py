"""Value types of a task-motion plan.

A plan is a start configuration and a sequence of steps; each step is a task action
(its text, as in a plan file: ``PICK-UP block_a front_table 0 -1``) refined into
segments executed in order: motions over some configuration variables, reparents of
frames (grasp, release), and changes of the contacts the scene allows (a grasp's finger
contacts, allowed before the approach and ended after the retreat). Values are
immutable; waypoint arrays are read-only.
Units: waypoints in rad (revolute) or m (prismatic); times in s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from tmkit.plan.errors import PlanError

FloatArray = npt.NDArray[np.float64]


def _frozen_array(values: npt.ArrayLike, ndim: int, what: str) -> FloatArray:
    array = np.array(values, dtype=np.float64)
    if array.ndim != ndim:
        raise PlanError(f"{what} must have {ndim} dimension(s), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise PlanError(f"{what} holds a value that is not finite (NaN or inf)")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class MotionSegment:
    """A motion over ``variables``: waypoints (one row each), optionally timed.

    ``times`` (s from the segment start, increasing from 0) is present when the motion
    was time-parametrized; plan files carry no times.
    """

    variables: tuple[str, ...]
    waypoints: FloatArray
    times: FloatArray | None = None

    def __post_init__(self) -> None:
        if not self.variables:
            raise PlanError("a motion names no variables")
        if len(set(self.variables)) != len(self.variables):
            raise PlanError(f"a motion names a variable twice: {' '.join(self.variables)}")
        waypoints = _frozen_array(self.waypoints, 2, "motion waypoints")
        if waypoints.shape[0] == 0:
            raise PlanError("a motion has no waypoints")
        if waypoints.shape[1] != len(self.variables):
            raise PlanError(
                f"motion waypoints have {waypoints.shape[1]} values, "
                f"but the motion names {len(self.variables)} variables"
            )
        object.__setattr__(self, "waypoints", waypoints)
        if self.times is not None:
            times = _frozen_array(self.times, 1, "motion times")
            if times.shape[0] != waypoints.shape[0]:
                raise PlanError(f"{times.shape[0]} times for {waypoints.shape[0]} waypoints")
            if times[0] != 0.0 or np.any(np.diff(times) <= 0.0):
                raise PlanError("motion times must start at 0 and increase")
            object.__setattr__(self, "times", times)

    @property
    def start(self) -> FloatArray:
        return self.waypoints[0]

    @property
    def end(self) -> FloatArray:
        return self.waypoints[-1]

    @property
    def duration(self) -> float:
        """Length of the motion in s (0 when untimed)."""
        return float(self.times[-1]) if self.times is not None else 0.0

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MotionSegment):
            return NotImplemented
        same_times = (self.times is None and other.times is None) or (
            self.times is not None
            and other.times is not None
            and np.array_equal(self.times, other.times)
        )
        return (
            self.variables == other.variables
            and np.array_equal(self.waypoints, other.waypoints)
            and same_times
        )

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Reparent:
    """Move ``frame`` under ``new_parent`` keeping its absolute pose."""

    frame: str
    new_parent: str


Pair = tuple[str, str]


def contact_pair(a: str, b: str) -> Pair:
    """The unordered pair of frames ``a`` and ``b``, as ``(first, second)`` in name order."""
    return (a, b) if a <= b else (b, a)


@dataclass(frozen=True)
class AllowedContacts:
    """From here on, the scene allows the pairs of frames ``allow`` to touch and no longer
    allows ``end`` (each an unordered pair in name order; the tuples sorted, disjoint).

    The original TMKit's plans had no such statement: a plan file writes it as a ``#@``
    line, which the original reads as a comment.
    """

    allow: tuple[Pair, ...] = ()
    end: tuple[Pair, ...] = ()

    def __post_init__(self) -> None:
        allow = tuple(sorted({contact_pair(a, b) for a, b in self.allow}))
        end = tuple(sorted({contact_pair(a, b) for a, b in self.end}))
        for a, b in allow + end:
            if not a or not b or a == b:
                raise PlanError(f"a contact pair needs two different frames, got ({a!r}, {b!r})")
        both = set(allow) & set(end)
        if both:
            a, b = min(both)
            raise PlanError(f"the contact of '{a}' and '{b}' is both allowed and ended")
        object.__setattr__(self, "allow", allow)
        object.__setattr__(self, "end", end)

    @property
    def empty(self) -> bool:
        return not self.allow and not self.end

    def then(self, later: AllowedContacts) -> AllowedContacts:
        """The one change that has the effect of this change followed by ``later``."""
        allow = (set(self.allow) | set(later.allow)) - set(later.end)
        end = (set(self.end) - set(later.allow)) | set(later.end)
        return AllowedContacts(tuple(allow), tuple(end))

    def applied_to(self, allowed: frozenset[Pair]) -> frozenset[Pair]:
        """The allowed pairs ``allowed`` after this change."""
        return (allowed | frozenset(self.allow)) - frozenset(self.end)


Segment = MotionSegment | Reparent | AllowedContacts


@dataclass(frozen=True)
class PlanStep:
    """One task action (``None`` for motion outside any action) and its segments."""

    action: str | None
    segments: tuple[Segment, ...] = ()

    @property
    def action_name(self) -> str | None:
        return self.action.split()[0] if self.action else None

    @property
    def action_arguments(self) -> tuple[str, ...]:
        return tuple(self.action.split()[1:]) if self.action else ()


@dataclass(frozen=True, eq=False)
class StartConfiguration:
    """The configuration a plan starts from: a value for each named variable."""

    variables: tuple[str, ...]
    values: FloatArray

    def __post_init__(self) -> None:
        values = _frozen_array(self.values, 1, "start configuration")
        if values.shape[0] != len(self.variables):
            raise PlanError(
                f"start configuration has {values.shape[0]} values for "
                f"{len(self.variables)} variables"
            )
        if len(set(self.variables)) != len(self.variables):
            raise PlanError("start configuration names a variable twice")
        object.__setattr__(self, "values", values)

    def as_dict(self) -> dict[str, float]:
        return {name: float(v) for name, v in zip(self.variables, self.values, strict=True)}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StartConfiguration):
            return NotImplemented
        return self.variables == other.variables and np.array_equal(self.values, other.values)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class PlanHeader:
    """Provenance written as header comments: the inputs the plan was made from."""

    semantics: tuple[str, ...] = ()
    task_domain: tuple[str, ...] = ()
    start_scene: tuple[str, ...] = ()
    goal_scene: tuple[str, ...] = ()


@dataclass(frozen=True)
class TaskMotionPlan:
    """A start configuration (optional) and the steps of the plan, in order."""

    steps: tuple[PlanStep, ...] = ()
    start: StartConfiguration | None = None
    header: PlanHeader = field(default_factory=PlanHeader)

    @property
    def actions(self) -> tuple[str, ...]:
        """The task actions, in order."""
        return tuple(step.action for step in self.steps if step.action is not None)

    def motions(self) -> tuple[MotionSegment, ...]:
        return tuple(
            s for step in self.steps for s in step.segments if isinstance(s, MotionSegment)
        )

    def reparents(self) -> tuple[Reparent, ...]:
        return tuple(s for step in self.steps for s in step.segments if isinstance(s, Reparent))

    def contact_changes(self) -> tuple[AllowedContacts, ...]:
        return tuple(
            s for step in self.steps for s in step.segments if isinstance(s, AllowedContacts)
        )
