"""Errors of the graph launcher: bad graph files, unresolvable nodes, failed launches."""

from tmkit.errors import TmkitError


class LaunchError(TmkitError):
    """A graph file that is malformed or names what does not exist, or a launch that
    cannot go on (an unwritable log directory, a child that cannot be started)."""
