"""Errors of task-motion plans and plan files."""

from tmkit.errors import TmkitError


class PlanError(TmkitError):
    """A malformed plan file, or a plan value that violates its invariants."""
