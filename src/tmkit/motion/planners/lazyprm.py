"""LazyPRM — ours, in Python on OMPL's API.

After R. Bohlin, L. E. Kavraki, "Path planning using lazy PRM", ICRA 2000.

The roadmap is built without any collision checking: the start and goal states and
``N`` uniform samples, each joined to its nearest neighbours within the range (at most
``k``). Then, until a path is found or time runs out:

1. search the roadmap for the shortest path from a start to a goal (A*, Euclidean edge
   lengths, the distance to the nearest goal as heuristic);
2. check the path's nodes not checked yet, from both ends inwards; a node in collision
   is removed with its edges, and the search starts again;
3. then check its edges not checked yet (``SpaceInformation.checkMotion``), from both
   ends inwards; a colliding edge is removed (its midpoint remembered), and the search
   starts again; nodes and edges found valid are marked so and never checked again;
4. when no path exists, *node enhancement*: add ``N_e`` nodes, half uniform and half
   near the midpoints of removed edges (the seeds of the paper: narrow passages lie
   there), and search again.
"""

from __future__ import annotations

import heapq
from typing import Any

import numpy as np

from tmkit.motion.planners.common import FloatArray, PythonPlanner, StateStore

#: Initial roadmap samples N, enhancement batch N_e, neighbours k.
INITIAL_SAMPLES = 200
ENHANCEMENT_SAMPLES = 100
NEIGHBOURS = 15
#: The search checks the termination condition every this many expansions.
POLL = 256
#: Node statuses.
UNKNOWN, VALID, INVALID = 0, 1, 2


class LazyPRM(PythonPlanner):
    """Lazy PRM (see the module docstring)."""

    def __init__(self, si: Any, planner_range: float | None = None) -> None:
        super().__init__(si, "LazyPRM", planner_range)
        self._reset()

    def _reset(self) -> None:
        self.store = StateStore(self.space, self.dimension)
        self.status_of: list[int] = []
        self.edges: list[dict[int, bool]] = []  # per node: neighbour -> edge checked valid
        self.seeds: list[FloatArray] = []  # midpoints of edges found in collision
        self.starts: list[int] = []
        self.goals: list[int] = []

    def clear(self) -> None:
        super().clear()
        self._reset()

    def solve(self, ptc: Any) -> Any:
        self.begin()
        starts, goals = self.start_states(), self.goal_states(ptc)
        if not starts:
            return self.status("INVALID_START")
        if not goals:
            return self.status("INVALID_GOAL")
        self._reset()  # one roadmap per query: the paper's single-query use
        self.starts = [self._add(q, VALID) for q in starts]
        self.goals = [self._add(q, VALID) for q in goals]
        self._grow(INITIAL_SAMPLES, ptc)
        while not ptc.eval():
            path = self._search(ptc)
            if path is None:
                self._grow(ENHANCEMENT_SAMPLES, ptc)
                continue
            if self._check(path, ptc):
                return self.solved([self.store.values[i].copy() for i in path])
        return self.status("TIMEOUT")

    # ------------------------------------------------------------------ roadmap
    def _add(self, values: FloatArray, status: int = UNKNOWN) -> int:
        near = [int(j) for j in self.store.near(values, self.range, NEIGHBOURS)]
        index = self.store.add(values)
        self.status_of.append(status)
        self.edges.append({})
        for j in near:
            if self.status_of[j] != INVALID:
                self.edges[index][j] = False
                self.edges[j][index] = False
        return index

    def _grow(self, count: int, ptc: Any) -> None:
        for i in range(count):
            if ptc.eval():
                return
            if self.seeds and i % 2 == 1:
                seed = self.seeds[self.rng.uniformInt(0, len(self.seeds) - 1)]
                values = self.sample_near(self.state(seed), self.neighbourhood / 4.0)
            else:
                values = self.sample_uniform()
            self._add(values)

    def _remove_node(self, index: int) -> None:
        self.status_of[index] = INVALID
        for j in self.edges[index]:
            self.edges[j].pop(index, None)
        self.edges[index] = {}

    def _remove_edge(self, a: int, b: int) -> None:
        self.edges[a].pop(b, None)
        self.edges[b].pop(a, None)
        self.seeds.append((self.store.values[a] + self.store.values[b]) / 2.0)

    # ------------------------------------------------------------------ search
    def _search(self, ptc: Any) -> list[int] | None:
        """The shortest start-to-goal path in the roadmap (node indices), or ``None``
        (also when ``ptc`` says stop: it is checked every :data:`POLL` expansions)."""
        values = self.store.values
        goal_values = values[self.goals]
        goal_set = set(self.goals)

        def heuristic(i: int) -> float:
            return float(np.min(np.linalg.norm(goal_values - values[i], axis=1)))

        best: dict[int, float] = {}
        came: dict[int, int] = {}
        frontier: list[tuple[float, float, int]] = []
        for s in self.starts:
            best[s] = 0.0
            came[s] = -1
            heapq.heappush(frontier, (heuristic(s), 0.0, s))
        expanded = 0
        while frontier:
            expanded += 1
            if expanded % POLL == 0 and ptc.eval():
                return None
            _, cost, node = heapq.heappop(frontier)
            if cost > best.get(node, np.inf):
                continue
            if node in goal_set:
                path = [node]
                while came[path[-1]] >= 0:
                    path.append(came[path[-1]])
                return path[::-1]
            for other in self.edges[node]:
                step = cost + float(np.linalg.norm(values[other] - values[node]))
                if step < best.get(other, np.inf):
                    best[other] = step
                    came[other] = node
                    heapq.heappush(frontier, (step + heuristic(other), step, other))
        return None

    def _check(self, path: list[int], ptc: Any) -> bool:
        """Check the path lazily (nodes, then edges, both from the ends inwards);
        whether it is valid. Invalid parts are removed from the roadmap."""
        for i in _ends_inwards(len(path)):
            node = path[i]
            if self.status_of[node] == UNKNOWN:
                if ptc.eval():
                    return False
                valid = bool(self.si.isValid(self.store.states[node]))
                self.status_of[node] = VALID if valid else INVALID
                if not valid:
                    self._remove_node(node)
                    return False
        for i in _ends_inwards(len(path) - 1):
            a, b = path[i], path[i + 1]
            if not self.edges[a][b]:
                if ptc.eval():
                    return False
                if not self.si.checkMotion(self.store.states[a], self.store.states[b]):
                    self._remove_edge(a, b)
                    return False
                self.edges[a][b] = self.edges[b][a] = True
        return True


def _ends_inwards(count: int) -> list[int]:
    """0, count-1, 1, count-2, ...: indices from both ends towards the middle."""
    order: list[int] = []
    low, high = 0, count - 1
    while low <= high:
        order.append(low)
        if high != low:
            order.append(high)
        low, high = low + 1, high - 1
    return order
