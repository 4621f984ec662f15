"""BiTRRT: the bidirectional transition-based RRT — ours, in Python on OMPL's API.

After D. Devaurs, T. Siméon, J. Cortés, "Enhancing the transition-based RRT to deal with
complex cost spaces", ICRA 2013 (BiT-RRT), which grows the T-RRT of L. Jaillet, J. Cortés,
T. Siméon, "Sampling-based path planning on configuration-space costmaps", IEEE T-RO
26(4), 2010, from both ends.

Two trees, one rooted at the start states and one at the goal states, grow in turn. An
iteration samples ``q_rand``, finds the nearest node ``q_near`` of the growing tree, steers
from it by at most the range ``δ`` to ``q_new``, and keeps ``q_new`` when

1. *minimal expansion control* (T-RRT): a *refinement* step (``|q_rand − q_near| < δ``)
   is refused while refinement nodes make more than ``ρ`` of the tree;
2. the *transition test* on the state cost ``c`` passes: refused above ``c_max``; always
   passed downhill or level; uphill passed with probability
   ``exp(−(c_new − c_near) / d / (K·T))`` (``d`` the step length, ``K`` the mean cost of
   the roots, or 1 when that is 0; ``T`` the tree's temperature). A pass uphill cools
   the tree (``T ← T/α``); after ``n_fail_max`` refusals in a row it heats up
   (``T ← T·α``);
3. the motion ``q_near → q_new`` is valid (``SpaceInformation.checkMotion``; the cheap
   cost test goes first).

Each new node then tries to connect the other tree: its nearest node there extends
towards it step by step, each step passing the validity and transition tests, until it
reaches it (a solution: the two branches joined) or a step fails.

The cost is the problem's optimization objective's ``stateCost`` (or a ``state_cost``
function given). With a constant cost — the path-length objective the motion layer sets
— every transition passes and BiTRRT is a bidirectional RRT with minimal expansion
control; with a cost map it prefers low-cost valleys, as in the papers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from tmkit.motion.planners.common import FloatArray, PythonPlanner, StateStore

#: Temperature rate α, initial temperature, refusals before heating (T-RRT's values).
TEMPERATURE_RATE = 2.0
INITIAL_TEMPERATURE = 1e-6
MAX_FAILURES = 20
#: Largest share ρ of refinement nodes in a tree (minimal expansion control).
REFINEMENT_RATIO = 0.1


class _Tree:
    def __init__(self, planner: BiTRRT, roots: list[FloatArray]) -> None:
        self.store = StateStore(planner.space, planner.dimension)
        self.parent: list[int] = []
        self.cost: list[float] = []
        self.temperature = INITIAL_TEMPERATURE
        self.failures = 0
        self.frontier = 0
        self.refinement = 0
        for root in roots:
            self.add(root, -1, planner.cost(root), frontier=True)

    def add(self, values: FloatArray, parent: int, cost: float, *, frontier: bool) -> int:
        self.parent.append(parent)
        self.cost.append(cost)
        if frontier:
            self.frontier += 1
        else:
            self.refinement += 1
        return self.store.add(values)

    def branch(self, index: int) -> list[FloatArray]:
        """Values from the root down to node ``index``."""
        found = []
        while index >= 0:
            found.append(self.store.values[index].copy())
            index = self.parent[index]
        return found[::-1]


class BiTRRT(PythonPlanner):
    """BiT-RRT (see the module docstring)."""

    def __init__(
        self,
        si: Any,
        planner_range: float | None = None,
        state_cost: Callable[[FloatArray], float] | None = None,
        cost_threshold: float = math.inf,
    ) -> None:
        super().__init__(si, "BiTRRT", planner_range)
        self.state_cost = state_cost
        self.cost_threshold = cost_threshold
        self.normalization = 1.0
        self._objective: Any = None

    def cost(self, values: FloatArray) -> float:
        if self.state_cost is not None:
            return float(self.state_cost(values))
        if self._objective is None:
            return 0.0
        return float(self._objective.stateCost(self.state(values)).value())

    def transition(self, tree: _Tree, c_near: float, c_new: float, step: float) -> bool:
        """The T-RRT transition test of a step of length ``step`` (rad) from cost
        ``c_near`` to ``c_new``; updates the tree's temperature."""
        if c_new > self.cost_threshold:
            return False
        if c_new <= c_near:
            return True
        slope = (c_new - c_near) / max(step, 1e-12)
        if self.rng.uniform01() < math.exp(-slope / (self.normalization * tree.temperature)):
            tree.temperature /= TEMPERATURE_RATE
            tree.failures = 0
            return True
        if tree.failures > MAX_FAILURES:
            tree.temperature *= TEMPERATURE_RATE
            tree.failures = 0
        else:
            tree.failures += 1
        return False

    def solve(self, ptc: Any) -> Any:
        self.begin()
        pdef = self.getProblemDefinition()
        self._objective = (
            pdef.getOptimizationObjective() if pdef.hasOptimizationObjective() else None
        )
        starts, goals = self.start_states(), self.goal_states(ptc)
        if not starts:
            return self.status("INVALID_START")
        if not goals:
            return self.status("INVALID_GOAL")
        roots = float(np.mean([self.cost(q) for q in starts + goals]))
        self.normalization = roots if roots > 1e-9 else 1.0  # K: the roots' mean cost
        trees = (_Tree(self, starts), _Tree(self, goals))
        growing = 0
        while not ptc.eval():
            tree, other = trees[growing], trees[1 - growing]
            new = self._extend(tree, self.sample_uniform())
            if new is not None:
                joined = self._connect(other, tree.store.values[new].copy())
                if joined is not None:
                    branch, other_branch = tree.branch(new), other.branch(joined)
                    path = branch + other_branch[::-1][1:]
                    return self.solved(path if growing == 0 else path[::-1])
            growing = 1 - growing
        return self.status("TIMEOUT")

    def _steer(self, tree: _Tree, near: int, target: FloatArray) -> tuple[FloatArray, float]:
        values = tree.store.values[near]
        distance = float(np.linalg.norm(target - values))
        if distance <= self.range:
            return target, distance
        t = self.range / distance
        return self.interpolate(tree.store.states[near], self.state(target), t), self.range

    def _extend(self, tree: _Tree, target: FloatArray) -> int | None:
        near = tree.store.nearest(target)
        refinement = float(np.linalg.norm(target - tree.store.values[near])) < self.range
        if refinement and tree.refinement > REFINEMENT_RATIO * (tree.frontier + tree.refinement):
            return None
        new, step = self._steer(tree, near, target)
        if step <= 0.0:
            return None
        c_new = self.cost(new)  # the cheap test first
        if not self.transition(tree, tree.cost[near], c_new, step):
            return None
        if not self.si.checkMotion(tree.store.states[near], self.state(new)):
            return None
        return tree.add(new, near, c_new, frontier=not refinement)

    def _connect(self, tree: _Tree, target: FloatArray) -> int | None:
        """Grow ``tree`` from its node nearest ``target`` towards it; the node reaching
        it, or ``None`` when a step fails."""
        current = tree.store.nearest(target)
        while True:
            new, step = self._steer(tree, current, target)
            if step <= 0.0:
                return current
            c_new = self.cost(new)
            if not self.transition(tree, tree.cost[current], c_new, step):
                return None
            if not self.si.checkMotion(tree.store.states[current], self.state(new)):
                return None
            current = tree.add(new, current, c_new, frontier=True)
            if step < self.range:  # reached the target
                return current

    def clear(self) -> None:
        super().clear()
        self._objective = None
