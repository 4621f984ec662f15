"""Calling the functions of a semantics file: their errors become clear messages.

A semantics function may fail in three ways, told apart here:

* a planning failure (:class:`~tmkit.semantics.errors.RefinementError`, only from a
  refinement) and a cancel (``MotionCancelledError``) pass through to the loop;
* an error the tmkit core raised on purpose (an unknown frame, a bad motion request)
  becomes a :class:`~tmkit.semantics.errors.SemanticsError` that names the function;
* any other exception is a bug in the semantics: a :class:`SemanticsError` naming the
  function, the exception, and the line of the semantics file where it was raised.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from tmkit.errors import SourceLocation, TmkitError
from tmkit.motion import MotionCancelledError
from tmkit.semantics.errors import RefinementError, SemanticsError

T = TypeVar("T")


def location_in_file(error: BaseException, origin: str) -> SourceLocation | None:
    """The deepest traceback entry of ``error`` in the file ``origin``, as a location."""
    wanted = str(Path(origin).resolve()) if origin else ""
    found: SourceLocation | None = None
    for entry in traceback.extract_tb(error.__traceback__):
        if wanted and str(Path(entry.filename).resolve()) == wanted:
            found = SourceLocation(
                origin, entry.lineno or 1, (entry.colno or 0) + 1, entry.line or None
            )
    return found


def call(origin: str, role: str, function: Callable[..., T], *args: object) -> T:
    """``function(*args)`` for the semantics function ``role`` of the file ``origin``."""
    try:
        return function(*args)
    except (RefinementError, MotionCancelledError):
        raise
    except SemanticsError as error:
        if error.location is not None:
            raise
        raise SemanticsError(
            f"{role}: {error.message}",
            location=location_in_file(error, origin),
            expected=error.expected,
        ) from None
    except TmkitError as error:
        raise SemanticsError(
            f"{role}: {error.message}",
            location=location_in_file(error, origin),
            expected=error.expected,
        ) from None
    except RecursionError:
        raise SemanticsError(f"{role} recursed without end") from None
    except Exception as error:
        raise SemanticsError(
            f"{role} raised {type(error).__name__}: {error}",
            location=location_in_file(error, origin),
        ) from None
