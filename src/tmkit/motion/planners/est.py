"""EST, the expansive-space tree planner — ours, in Python on OMPL's API.

After D. Hsu, J.-C. Latombe, R. Motwani, "Path planning in expansive configuration
spaces", ICRA 1997 (and Int. J. Computational Geometry & Applications 9(4–5), 1999), in
its bidirectional form: one tree rooted at the start states, one at the goal states.

Each iteration expands one tree (in turn):

1. pick a node ``x`` with probability proportional to ``1 / w(x)``, where ``w(x)`` is the
   number of the tree's nodes within the neighbourhood radius of ``x`` (the paper's
   weight: sparsely explored regions are expanded first). Weights are kept exact,
   updated as nodes are added;
2. draw ``y`` uniformly in the neighbourhood of ``x`` (the box around it whose diagonal
   is the range);
3. keep ``y`` as a child of ``x`` if it is valid and the motion ``x → y`` is valid;
4. try to join the other tree: if its node nearest ``y`` is within the range and the
   motion between them is valid, the two branches make the path.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tmkit.motion.planners.common import FloatArray, PythonPlanner, StateStore

#: The neighbourhood radius for the weights, as a fraction of the range.
NEIGHBOURHOOD = 0.5


class _Tree:
    def __init__(self, planner: EST, roots: list[FloatArray], radius: float) -> None:
        self.store = StateStore(planner.space, planner.dimension)
        self.parent: list[int] = []
        self.radius = radius
        self._weights = np.zeros(64)
        for root in roots:
            self.add(root, -1)

    @property
    def weights(self) -> FloatArray:
        return self._weights[: len(self.store)]

    def add(self, values: FloatArray, parent: int) -> int:
        n = len(self.store)
        if n:
            close = self.store.distances(values) <= self.radius
            self._weights[:n][close] += 1.0
            own = 1.0 + float(np.count_nonzero(close))
        else:
            own = 1.0
        if n == len(self._weights):
            self._weights = np.concatenate([self._weights, np.zeros(n)])
        self._weights[n] = own
        self.parent.append(parent)
        return self.store.add(values)

    def pick(self, uniform01: float) -> int:
        """A node drawn with probability ∝ 1 / w."""
        inverse = 1.0 / self.weights
        total = np.cumsum(inverse)
        return int(min(np.searchsorted(total, uniform01 * total[-1]), len(total) - 1))

    def branch(self, index: int) -> list[FloatArray]:
        found = []
        while index >= 0:
            found.append(self.store.values[index].copy())
            index = self.parent[index]
        return found[::-1]


class EST(PythonPlanner):
    """Bidirectional EST (see the module docstring)."""

    def __init__(self, si: Any, planner_range: float | None = None) -> None:
        super().__init__(si, "EST", planner_range)

    def solve(self, ptc: Any) -> Any:
        self.begin()
        starts, goals = self.start_states(), self.goal_states(ptc)
        if not starts:
            return self.status("INVALID_START")
        if not goals:
            return self.status("INVALID_GOAL")
        radius = NEIGHBOURHOOD * self.range
        trees = (_Tree(self, starts, radius), _Tree(self, goals, radius))
        growing = 0
        while not ptc.eval():
            tree, other = trees[growing], trees[1 - growing]
            x = tree.pick(self.rng.uniform01())
            y = self.sample_near(tree.store.states[x], self.neighbourhood)
            y_state = self.state(y)
            if self.si.isValid(y_state) and self.si.checkMotion(tree.store.states[x], y_state):
                new = tree.add(y, x)
                near = other.store.nearest(y)
                close = float(np.linalg.norm(other.store.values[near] - y)) <= self.range
                if close and self.si.checkMotion(y_state, other.store.states[near]):
                    path = tree.branch(new) + other.branch(near)[::-1]
                    return self.solved(path if growing == 0 else path[::-1])
            growing = 1 - growing
        return self.status("TIMEOUT")
