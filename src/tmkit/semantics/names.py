"""Names of task objects made from several parts, as the original TMKit wrote them.

Task objects that stand for places are named by joining their parts with ``__``:
the cell (i, j) of surface ``front_table`` is ``front_table__1__-2`` (:func:`mangle`).
Plan files show such names split into their parts, ``front_table 1 -2``
(:func:`action_text`). :func:`grid_index` is the discretization the Baxter demos use:
an offset ``x`` on a surface is cell ``round(x / resolution)``, rounding halves away
from zero (as Python 2's ``round`` did).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable

SEPARATOR = "__"
_INTEGER = re.compile(r"-?[0-9]+")


def mangle(*parts: object) -> str:
    """The parts joined with ``__``: ``mangle("front_table", 0, -1)`` is
    ``"front_table__0__-1"``."""
    return SEPARATOR.join(str(p) for p in parts)


def unmangle(name: str) -> tuple[str | int, ...]:
    """The parts of a mangled name, integers as ``int``:
    ``unmangle("front_table__0__-1")`` is ``("front_table", 0, -1)``; a name without
    ``__`` is a 1-tuple."""
    return tuple(int(p) if _INTEGER.fullmatch(p) else p for p in name.split(SEPARATOR))


def action_text(name: str, args: Iterable[str]) -> str:
    """A ground action as plan files show it: mangled arguments split into their parts,
    ``PUT-DOWN block_a front_table 0 -1``."""
    words = [name]
    for arg in args:
        words.extend(str(p) for p in unmangle(arg))
    return " ".join(words)


def round_half_away(value: float) -> int:
    """``value`` rounded to the nearest integer, halves away from zero."""
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


def grid_index(offset: float, resolution: float) -> int:
    """The grid cell of an offset (m) on a grid of ``resolution`` (m)."""
    return round_half_away(offset / resolution)
