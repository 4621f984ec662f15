"""Errors of recording and replay: message definitions, QoS metadata, MCAP files."""

from tmkit.errors import TmkitError


class BagError(TmkitError):
    """A bad or unreadable recording, an output that cannot be written, a message type
    whose definition cannot be found, or malformed recording metadata."""


class NotMcapError(BagError):
    """The file is not an MCAP file at all (no MCAP magic at its start)."""


class DefinitionNotFoundError(BagError):
    """No installed interface file defines a message type (under any ament prefix)."""
