"""The render layer's error: an input that cannot be turned into pictures.

A plan that names variables or frames the scene lacks, a recording without the topics a
picture needs, an output that cannot be written, bad render options. Messages name the
file (and where known the line and column, or the topic or option) and say what was
expected.
"""

from __future__ import annotations

from tmkit.errors import TmkitError


class RenderError(TmkitError):
    """An input, option or output the render layer cannot use."""
