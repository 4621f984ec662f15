"""Which topics a recorder records and a player plays: include and exclude regular
expressions, matched against the whole topic name (as rosbag2's ``--regex`` and
``--exclude-regex`` do)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

from tmkit.bag.errors import BagError


def _compile(patterns: Sequence[str], parameter: str) -> tuple[re.Pattern[str], ...]:
    compiled = []
    for pattern in patterns:
        try:
            compiled.append(re.compile(pattern))
        except re.error as error:
            raise BagError(
                f"parameter {parameter}: '{pattern}' is not a regular expression: {error}",
                expected="a Python regular expression matching whole topic names, e.g. /tf.*",
            ) from error
    return tuple(compiled)


@dataclass(frozen=True)
class TopicFilter:
    """Accepts a topic when it matches one of ``include`` (or ``include`` is empty) and
    none of ``exclude``. Raises :class:`BagError` for a pattern that does not compile."""

    include: tuple[str, ...] = ()
    exclude: tuple[str, ...] = ()
    _include: tuple[re.Pattern[str], ...] = field(init=False, repr=False, compare=False)
    _exclude: tuple[re.Pattern[str], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "include", tuple(p for p in self.include if p))
        object.__setattr__(self, "exclude", tuple(p for p in self.exclude if p))
        object.__setattr__(self, "_include", _compile(self.include, "include"))
        object.__setattr__(self, "_exclude", _compile(self.exclude, "exclude"))

    def accepts(self, topic: str) -> bool:
        if self._include and not any(p.fullmatch(topic) for p in self._include):
            return False
        return not any(p.fullmatch(topic) for p in self._exclude)
