"""State validity of a chain through the scene layer's collision checker, and the
collection of colliding frames for the semantics' collision constraint.

:class:`ChainValidity` maps chain values to the full configuration (every other variable
stays where the chain was made for) and asks the scene's
:class:`~tmkit.scene.collision.CollisionChecker` (broadphase, first contact). Attached
objects are included: after a reparent the grasped object's geometry is carried by the
gripper's joint; allowed pairs are honoured by the checker.

A failed check is recorded in a :class:`CollisionLog`: which frame pairs were in contact
(a full narrow-phase pass, ~40× the cost of the fast check, so done for at most
``max_queries`` failures of a request: the first ones, then every ``stride``-th).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.scene.chain import Chain
from tmkit.scene.collision import CollisionChecker

FloatArray = npt.NDArray[np.float64]


class CollisionLog:
    """Frame pairs seen in contact by the failed checks of one request."""

    def __init__(self, max_queries: int = 64, stride: int = 25) -> None:
        self.max_queries = max_queries
        self.stride = stride
        self.failures = 0
        self.queries = 0
        self.counts: Counter[tuple[str, str]] = Counter()

    def wants(self, forced: bool = False) -> bool:
        """Whether the next failure should be examined (always when ``forced``, e.g. for
        a goal candidate, while queries are left)."""
        if self.queries >= self.max_queries:
            return False
        return forced or self.failures <= self.max_queries // 2 or self.failures % self.stride == 0

    def record(self, pairs: tuple[tuple[str, str], ...]) -> None:
        self.queries += 1
        self.counts.update(pairs)

    def pairs(self) -> tuple[tuple[str, str], ...]:
        """The pairs seen, most often first (ties by name)."""
        return tuple(sorted(self.counts, key=lambda pair: (-self.counts[pair], pair)))


class ChainValidity:
    """Collision checks of a chain's values (rad or m, in ``chain.variables`` order)."""

    def __init__(
        self, checker: CollisionChecker, chain: Chain, log: CollisionLog | None = None
    ) -> None:
        self.checker = checker
        self.chain = chain
        self.log = log if log is not None else CollisionLog()
        self.lower = chain.lower
        self.upper = chain.upper
        self._full = chain.base.vector.copy()
        self._indices = [int(i) for i in chain.indices]
        self.checks = 0

    def __len__(self) -> int:
        return len(self._indices)

    def full_vector(self, q: npt.ArrayLike) -> FloatArray:
        """The full configuration vector for chain values ``q`` (a new array)."""
        full = self._full.copy()
        full[self._indices] = q
        return full

    def is_valid(self, q: npt.ArrayLike, *, examine: bool = False) -> bool:
        """Whether chain values ``q`` are within limits and collision-free. A collision
        is examined for its frames when the log wants it (always if ``examine``)."""
        values = np.asarray(q, dtype=np.float64)
        if np.any(values < self.lower) or np.any(values > self.upper):
            return False
        full = self._full
        full[self._indices] = values
        return self._check(full, examine)

    def _check(self, full: FloatArray, examine: bool) -> bool:
        self.checks += 1
        if not self.checker.in_collision(full):
            return True
        log = self.log
        log.failures += 1
        if log.wants(examine):
            log.record(self.checker.colliding_pairs(full))
        return False

    def colliding_pairs(self, q: npt.ArrayLike) -> tuple[tuple[str, str], ...]:
        """Every pair of frames in contact at chain values ``q``."""
        return self.checker.colliding_pairs(self.full_vector(q))

    def ompl_checker(self) -> Callable[[Any], bool]:
        """A state validity function for OMPL (reads ``state[i]``). It holds this object,
        never an OMPL object (no reference cycle through C++)."""
        full = self._full
        pairs = list(enumerate(self._indices))
        check = self._check

        def valid(state: Any) -> bool:
            for j, index in pairs:
                full[index] = state[j]
            return check(full, False)

        return valid
