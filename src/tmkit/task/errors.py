"""Errors of the task layer: PDDL input, facts from code, constraints and planners.

:class:`TaskError` is the base; every error the task layer raises on purpose derives
from it. Errors in PDDL files carry a :class:`~tmkit.errors.SourceLocation`; errors in
facts given from code name the offending expression and its position in the list
(``init[3]: ['ONTABLE', 'block_a']``) in the message instead.
"""

from __future__ import annotations

from tmkit.errors import TmkitError


class TaskError(TmkitError):
    """Base of every error of the task layer."""


class PddlError(TaskError):
    """A PDDL domain or problem is malformed, inconsistent or uses an unsupported feature."""


class FactError(TaskError):
    """Objects, facts or a goal given from code (nested prefix lists) are invalid."""


class ConstraintError(TaskError):
    """A planner constraint names unknown operators or facts, or a planner cannot honour it."""


class PlannerError(TaskError):
    """A planner could not run (for example, the Fast Downward binary is missing or failed)."""
