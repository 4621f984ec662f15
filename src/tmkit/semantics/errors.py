"""Errors of the domain semantics: a bad semantics file or a bug in one, and the planning
failure a refinement raises.

* :class:`SemanticsError` — the semantics file cannot be loaded (syntax, a missing
  registration), or one of its functions misbehaved (raised an unexpected exception,
  returned something that is not a fact list or a plan fragment). The message names
  the function and the line of the semantics file where it went wrong. The task–motion
  loop stops on it: a bug is not retried.
* :class:`RefinementError` — an operator could not be refined into motion (no motion
  found within the time given, no collision-free grasp, ...). The loop catches it, adds
  a constraint and asks the task planner for another plan. ``colliding_frames`` lists
  the frame pairs seen in collision, for the collision constraint.
"""

from __future__ import annotations

from tmkit.errors import SourceLocation, TmkitError

FramePairs = tuple[tuple[str, str], ...]


class SemanticsError(TmkitError):
    """A semantics file is malformed, or one of its functions failed unexpectedly."""


class RefinementError(TmkitError):
    """An operator could not be refined into motion (a planning failure, caught by the
    task–motion loop). ``colliding_frames``: the frame pairs seen in collision."""

    def __init__(
        self,
        message: str,
        *,
        colliding_frames: FramePairs = (),
        location: SourceLocation | None = None,
    ) -> None:
        self.colliding_frames = tuple(colliding_frames)
        super().__init__(message, location=location)

    def __reduce__(self) -> tuple[object, ...]:
        return (type(self), (self.message,), {"colliding_frames": self.colliding_frames})

    def frame_names(self) -> tuple[str, ...]:
        """Every frame named by :attr:`colliding_frames`, most often seen first."""
        seen: dict[str, None] = {}
        for a, b in self.colliding_frames:
            seen.setdefault(a)
            seen.setdefault(b)
        return tuple(seen)
