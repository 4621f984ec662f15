"""Errors of the control layer."""

from __future__ import annotations

from tmkit.control.codes import ResultCode
from tmkit.errors import SourceLocation, TmkitError


class ControlError(TmkitError):
    """An invalid trajectory or controller setting."""


class GoalRejectedError(ControlError):
    """A goal (a plan or a trajectory) that cannot be executed; ``code`` says why in the
    terms of the action's result codes, the message names the field."""

    def __init__(
        self,
        message: str,
        code: ResultCode = ResultCode.INVALID_GOAL,
        *,
        location: SourceLocation | None = None,
        expected: str | None = None,
    ) -> None:
        self.code = code
        super().__init__(message, location=location, expected=expected)

    def __reduce__(self) -> tuple[object, ...]:
        return (_rebuild_rejected, (self.message, int(self.code), self.location, self.expected))


def _rebuild_rejected(
    message: str, code: int, location: SourceLocation | None, expected: str | None
) -> GoalRejectedError:
    return GoalRejectedError(message, ResultCode(code), location=location, expected=expected)
