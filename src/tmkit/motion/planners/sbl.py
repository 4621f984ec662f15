"""SBL, the single-query bi-directional lazy planner — ours, in Python on OMPL's API.

After G. Sánchez, J.-C. Latombe, "A single-query bi-directional probabilistic roadmap
planner with lazy collision checking", ISRR 2001 (Springer STAR 6, 2003).

Two trees of milestones grow, one from the start states and one from the goal states;
only milestones are checked when made, edges are checked lazily:

- **Expansion** (each tree in turn): pick a milestone with probability inversely
  proportional to the local density — a non-empty cell of a grid over a projection of
  the space (the state space's default OMPL projection) uniformly, then a milestone in
  it uniformly; draw a new configuration uniformly in the box around it whose diagonal
  is the range; if that is in collision, draw again within half the distance, up to
  :data:`SHRINK_ATTEMPTS` times. The valid one becomes a child milestone (its edge untested).
- **Connection**: the other tree's milestone nearest the new one, if within the range,
  gives a *bridge*; the path root → … → bridge → … → root is then tested.
- **Lazy path test**: every untested edge of the path is refined one level at a time —
  level ``l`` checks the points at odd multiples of ``2^-l`` along the edge — all edges
  level by level, so a collision anywhere is met early; an edge is safe once its points
  are at most the motion resolution apart. Levels reached are kept with the edge.
- **Failure**: a colliding bridge is dropped; a colliding tree edge is removed, which
  cuts the tree: the part cut off holds the bridge's end, so it is re-rooted there and
  handed to the other tree through the bridge (with the tests already made).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tmkit.motion.planners.common import FloatArray, IntArray, PythonPlanner, StateStore

#: Tries at drawing a valid milestone, halving the distance each time.
SHRINK_ATTEMPTS = 5


class SBL(PythonPlanner):
    """SBL (see the module docstring)."""

    def __init__(self, si: Any, planner_range: float | None = None) -> None:
        super().__init__(si, "SBL", planner_range)
        self.projection: Any = None
        self._reset()

    def _reset(self) -> None:
        self.store = StateStore(self.space, self.dimension)
        self.tree_of: list[int] = []  # 0: the start tree, 1: the goal tree
        self.parent: list[int] = []  # -1 for a root
        self.children: list[set[int]] = []
        self.cells: tuple[dict[tuple[int, ...], list[int]], ...] = ({}, {})
        self.cell_of: list[tuple[int, ...]] = []
        self.levels: dict[tuple[int, int], int] = {}  # edge -> bisection level tested
        self.transfers = 0  # branches handed to the other tree

    def clear(self) -> None:
        super().clear()
        self._reset()

    # ------------------------------------------------------------------ solving
    def solve(self, ptc: Any) -> Any:
        self.begin()
        starts, goals = self.start_states(), self.goal_states(ptc)
        if not starts:
            return self.status("INVALID_START")
        if not goals:
            return self.status("INVALID_GOAL")
        self.projection = self.space.getDefaultProjection()
        self.coordinates = np.zeros(int(self.projection.getDimension()), dtype=np.int32)
        self._reset()
        for tree, roots in ((0, starts), (1, goals)):
            for q in roots:
                self._add(q, tree, -1)
        growing = 0
        while not ptc.eval():
            new = self._expand(growing)
            if new is not None:
                path = self._connect(new, ptc)
                if path is not None:
                    return self.solved([self.store.values[i].copy() for i in path])
            growing = 1 - growing
        return self.status("TIMEOUT")

    def _add(self, values: FloatArray, tree: int, parent: int) -> int:
        index = self.store.add(values)
        self.tree_of.append(tree)
        self.parent.append(parent)
        self.children.append(set())
        if parent >= 0:
            self.children[parent].add(index)
        self.projection.computeCoordinates(self.store.states[index], self.coordinates)
        cell = tuple(int(c) for c in self.coordinates)
        self.cell_of.append(cell)
        self.cells[tree].setdefault(cell, []).append(index)
        return index

    def _expand(self, tree: int) -> int | None:
        cells = self.cells[tree]
        keys = list(cells)
        members = cells[keys[self.rng.uniformInt(0, len(keys) - 1)]]
        milestone = members[self.rng.uniformInt(0, len(members) - 1)]
        distance = self.neighbourhood
        for _ in range(SHRINK_ATTEMPTS):
            values = self.sample_near(self.store.states[milestone], distance)
            if self.si.isValid(self.state(values)):
                return self._add(values, tree, milestone)
            distance /= 2.0
        return None

    def _connect(self, new: int, ptc: Any) -> list[int] | None:
        tree = self.tree_of[new]
        others = np.array(
            [i for i, t in enumerate(self.tree_of) if t != tree], dtype=np.intp
        ).reshape(-1)
        if others.size == 0:
            return None
        near = self.store.nearest(self.store.values[new], others)
        if float(np.linalg.norm(self.store.values[near] - self.store.values[new])) > self.range:
            return None
        start_end, goal_end = (new, near) if tree == 0 else (near, new)
        path = self._branch(start_end)[::-1] + self._branch(goal_end)
        bridge = (start_end, goal_end)
        return path if self._test(path, bridge, ptc) else None

    def _branch(self, index: int) -> list[int]:
        """``index`` and its ancestors up to its tree's root."""
        found = [index]
        while self.parent[found[-1]] >= 0:
            found.append(self.parent[found[-1]])
        return found

    # ------------------------------------------------------------------ lazy test
    def _needed(self, a: int, b: int) -> int:
        length = float(np.linalg.norm(self.store.values[a] - self.store.values[b]))
        if length <= self.resolution:
            return 0
        return math.ceil(math.log2(length / self.resolution))

    def _test(self, path: list[int], bridge: tuple[int, int], ptc: Any) -> bool:
        """Refine the path's untested edges level by level; whether all are safe. A
        colliding edge is handled (:meth:`_cut`) before returning ``False``."""
        edges = [(path[i], path[i + 1]) for i in range(len(path) - 1)]
        while True:
            pending = [e for e in edges if self.levels.get(_key(*e), 0) < self._needed(*e)]
            if not pending:
                return True
            for a, b in pending:
                if ptc.eval():
                    return False
                level = self.levels.get(_key(a, b), 0) + 1
                count = 2 ** (level - 1)
                for j in range(count):
                    t = (2 * j + 1) / (2 * count)
                    point = self.interpolate(self.store.states[a], self.store.states[b], t)
                    if not self.si.isValid(self.state(point)):
                        self.levels.pop(_key(a, b), None)
                        if (a, b) != bridge:
                            self._cut(a, b, bridge)
                        return False
                self.levels[_key(a, b)] = level

    def _cut(self, a: int, b: int, bridge: tuple[int, int]) -> None:
        """Remove tree edge a–b; hand the part cut off (which holds the bridge's end in
        that tree) to the other tree, re-rooted at that end and hung on the bridge."""
        child = a if self.parent[a] == b else b
        tree = self.tree_of[child]
        self.children[self.parent[child]].discard(child)
        self.parent[child] = -1
        mine, theirs = (bridge[0], bridge[1]) if self.tree_of[bridge[0]] == tree else bridge[::-1]
        # Reverse the parent links from the bridge's end up to the cut child.
        previous, node = theirs, mine
        while node != -1:
            above = self.parent[node]
            if above >= 0:
                self.children[above].discard(node)
            self.parent[node] = previous
            self.children[previous].add(node)
            previous, node = node, (above if node != child else -1)
        for moved in self._subtree(mine):
            self._move(moved, 1 - tree)
        self.transfers += 1

    def _subtree(self, root: int) -> IntArray:
        found, stack = [], [root]
        while stack:
            node = stack.pop()
            found.append(node)
            stack.extend(self.children[node])
        return np.array(found, dtype=np.intp)

    def _move(self, index: int, tree: int) -> None:
        old = self.tree_of[index]
        cell = self.cell_of[index]
        members = self.cells[old][cell]
        members.remove(index)
        if not members:
            del self.cells[old][cell]
        self.tree_of[index] = tree
        self.cells[tree].setdefault(cell, []).append(index)


def _key(a: int, b: int) -> tuple[int, int]:
    return (a, b) if a < b else (b, a)
