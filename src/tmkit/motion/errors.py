"""Errors of the motion layer."""

from tmkit.errors import TmkitError


class MotionError(TmkitError):
    """Bad motion-planning input (unknown variables, invalid limits, ...)."""


class MotionPlanningError(MotionError):
    """No motion was found (within the time given); the task-motion loop catches it.

    ``colliding_frames`` lists the frame pairs seen in collision by failed validity
    checks, for the semantics' collision constraint.
    """

    def __init__(self, message: str, *, colliding_frames: tuple[tuple[str, str], ...] = ()) -> None:
        self.colliding_frames = colliding_frames
        super().__init__(message)

    def __reduce__(self) -> tuple[object, ...]:
        return (type(self), (self.message,), {"colliding_frames": self.colliding_frames})


class MotionCancelledError(MotionError):
    """The planning request was cancelled through its :class:`~tmkit.motion.cancel.CancelToken`
    (not a planning failure: the loop should stop, not add a constraint)."""
