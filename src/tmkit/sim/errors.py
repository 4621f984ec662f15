"""The simulation layer's error: a scene MuJoCo cannot simulate, bad simulation settings,
or a request the simulation refuses.

Every error the simulation layer raises on purpose is a :class:`SimError`. Errors about a
setting name the setting (``object_offsets.block_z``) and say what was expected; errors
about a scene name the frame or mesh file involved.
"""

from __future__ import annotations

from tmkit.errors import TmkitError


class SimError(TmkitError):
    """A scene, setting or request the simulation cannot use."""
