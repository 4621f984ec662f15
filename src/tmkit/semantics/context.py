"""What refinement functions plan with: the motion planner, its settings and the cancel
token of the running task–motion loop.

A :class:`RefinementContext` belongs to one planning run (one thread). The loop sets
the motion time budget (it grows with the task horizon) and, before each operator, the
attempt number that seeds the motion planners; the operator builders of
:mod:`tmkit.semantics.builders` call :meth:`RefinementContext.plan`, which turns the
motion layer's planning failure into a :class:`~tmkit.semantics.errors.RefinementError`
and counts the time spent in motion planning.
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass

from tmkit.motion import (
    CancelToken,
    MotionCancelledError,
    MotionError,
    MotionPlanner,
    MotionPlanningError,
    MotionResult,
    MotionSettings,
)
from tmkit.semantics.errors import RefinementError, SemanticsError

#: Seeds stay below this (OMPL takes an unsigned 32-bit seed; the motion layer wants ≥ 0).
SEED_RANGE = 2**31 - 1


@dataclass(frozen=True)
class MotionCall:
    """One request to the motion layer: what was asked, how long it took (s), whether it
    found a motion."""

    kind: str
    seconds: float
    succeeded: bool


class RefinementContext:
    """The motion planner and settings of one planning run (see the module docstring)."""

    def __init__(
        self,
        planner: MotionPlanner,
        settings: MotionSettings,
        cancel: CancelToken | None = None,
    ) -> None:
        self.planner = planner
        self.settings = settings
        self.cancel = cancel if cancel is not None else CancelToken()
        self.calls: list[MotionCall] = []
        self._attempt = "start"
        self._counter = 0

    # ------------------------------------------------------------------ set by the loop
    def begin_attempt(self, key: str) -> None:
        """Start refining an operator: ``key`` names it and its attempt (seeds follow it)."""
        self._attempt = key
        self._counter = 0

    def with_timeout(self, timeout: float) -> None:
        """Give each motion request ``timeout`` s from now on."""
        self.settings = self.settings.with_(timeout=timeout)

    @property
    def motion_time(self) -> float:
        """Time spent in the motion layer so far, s."""
        return sum(call.seconds for call in self.calls)

    # ------------------------------------------------------------------ used by builders
    def next_settings(self) -> MotionSettings:
        """The settings of the next motion request: a seed of its own, derived from the
        attempt key and the request's position in it (runs repeat exactly)."""
        self._counter += 1
        text = f"{self.settings.seed}/{self._attempt}/{self._counter}"
        return self.settings.with_(seed=zlib.crc32(text.encode()) % SEED_RANGE)

    def plan(self, kind: str, request: Callable[[MotionSettings], MotionResult]) -> MotionResult:
        """Run one motion request (``request(settings)``), mapping its errors: no motion →
        :class:`RefinementError`; bad input from the semantics → :class:`SemanticsError`;
        a cancel passes through as ``MotionCancelledError``."""
        settings = self.next_settings()
        began = time.monotonic()
        succeeded = False
        try:
            result = request(settings)
            succeeded = True
            return result
        except MotionCancelledError:
            raise
        except MotionPlanningError as error:
            raise RefinementError(
                f"{kind}: {error.message}", colliding_frames=error.colliding_frames
            ) from None
        except MotionError as error:
            raise SemanticsError(
                f"{kind}: the motion request is invalid: {error.message}",
                expected=error.expected,
            ) from None
        finally:
            self.calls.append(MotionCall(kind, time.monotonic() - began, succeeded))
