"""Errors of the task–motion planner: bad inputs to a planning run.

Normal outcomes of planning (no plan within the steps, timed out, cancelled, an invalid
start) are not errors: they are :class:`~tmkit.tmp.outcome.Outcome` values of a
:class:`~tmkit.tmp.outcome.TmpResult`. :class:`TmpError` is for requests that cannot be
run at all: inputs that are missing or contradict each other, unknown names.
"""

from tmkit.errors import TmkitError


class TmpError(TmkitError):
    """A task–motion planning request is malformed (files, options, names)."""
