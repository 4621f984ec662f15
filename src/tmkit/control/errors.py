"""Errors of the control layer."""

from tmkit.errors import TmkitError


class ControlError(TmkitError):
    """An invalid trajectory or controller setting."""
