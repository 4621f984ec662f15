"""What our Python planners share: a base class on OMPL's ``ob.Planner`` and a growable
store of states with nearest-neighbour queries.

:class:`PythonPlanner` reads the problem through OMPL (``getPlannerInputStates``:
starts, and goal states sampled from the goal), samples with the space information's
state sampler, checks states and motions with ``SpaceInformation.isValid`` /
``checkMotion`` (so the validity checker and motion resolution are the problem's),
interpolates with the state space, stops on the ``PlannerTerminationCondition``, and
returns an OMPL ``PathGeometric`` through the problem definition. Its random numbers
come from an ``ompl.util.RNG`` made at ``solve`` (seeded by OMPL's seed, so runs repeat).

Nearest-neighbour queries run in numpy over a copy of every state's values, with the
Euclidean metric, which is the ``RealVectorStateSpace``'s own ``distance`` (checked by
the tests); calling ``distance`` per pair from Python would cost O(n) calls per query.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]

#: The default longest extension, as a fraction of the space's extent (OMPL's too).
RANGE_FRACTION = 0.2


class StateStore:
    """States (OMPL states kept alive, and their values in a numpy array), by index."""

    def __init__(self, space: Any, dimension: int) -> None:
        self.space = space
        self.dimension = dimension
        self._values = np.zeros((64, dimension))
        self.states: list[Any] = []

    def __len__(self) -> int:
        return len(self.states)

    @property
    def values(self) -> FloatArray:
        """The values of every state (a view: do not keep it past the next ``add``)."""
        return self._values[: len(self.states)]

    def add(self, values: FloatArray) -> int:
        """Store a new state with ``values``; its index."""
        n = len(self.states)
        if n == len(self._values):
            grown = np.zeros((2 * n, self.dimension))
            grown[:n] = self._values
            self._values = grown
        self._values[n] = values
        state = self.space.allocState()
        for i in range(self.dimension):
            state[i] = float(values[i])
        self.states.append(state)
        return n

    def distances(self, values: FloatArray, among: IntArray | None = None) -> FloatArray:
        """Euclidean distances from ``values`` to every state (or to those ``among``)."""
        points = self.values if among is None else self._values[among]
        return np.asarray(np.sqrt(np.sum((points - values) ** 2, axis=1)))

    def nearest(self, values: FloatArray, among: IntArray | None = None) -> int:
        """The index of the state nearest ``values`` (of those ``among``, if given)."""
        d = self.distances(values, among)
        best = int(np.argmin(d))
        return best if among is None else int(among[best])

    def near(self, values: FloatArray, radius: float, limit: int) -> IntArray:
        """Indices of at most ``limit`` states within ``radius``, nearest first."""
        d = self.distances(values)
        inside = np.nonzero(d <= radius)[0]
        order = inside[np.argsort(d[inside], kind="stable")]
        return np.asarray(order[:limit], dtype=np.intp)


class PythonPlanner(ob.Planner):
    """Base of our planners (see the module docstring). ``planner_range`` (rad) is the
    longest straight extension; ``None`` gives :data:`RANGE_FRACTION` of the extent."""

    def __init__(self, si: Any, name: str, planner_range: float | None = None) -> None:
        super().__init__(si, name)
        self.si = si
        self.planner_range = planner_range
        self.space = si.getStateSpace()
        self.dimension = int(si.getStateDimension())
        self.range = 0.0
        self.neighbourhood = 0.0
        self.resolution = 0.0
        self.rng: Any = None
        self.sampler: Any = None

    def setup(self) -> None:
        super().setup()
        extent = float(self.si.getMaximumExtent())
        self.range = self.planner_range or RANGE_FRACTION * extent
        # Half-width of the box around a state whose diagonal is the range.
        self.neighbourhood = self.range / math.sqrt(max(1, self.dimension))
        self.resolution = float(self.space.getLongestValidSegmentLength())

    def begin(self) -> None:
        """Per-solve state: a random number generator and a state sampler."""
        if self.range <= 0.0:
            self.setup()
        self.rng = ou.RNG()
        self.sampler = self.si.allocStateSampler()

    def values_of(self, state: Any) -> FloatArray:
        return np.array([state[i] for i in range(self.dimension)], dtype=np.float64)

    def sample_uniform(self) -> FloatArray:
        state = self.si.allocState()
        self.sampler.sampleUniform(state)
        return self.values_of(state)

    def sample_near(self, near: Any, distance: float) -> FloatArray:
        """A uniform sample within ``distance`` (per coordinate) of state ``near``."""
        state = self.si.allocState()
        self.sampler.sampleUniformNear(state, near, distance)
        return self.values_of(state)

    def state(self, values: FloatArray) -> Any:
        state = self.si.allocState()
        for i in range(self.dimension):
            state[i] = float(values[i])
        return state

    def interpolate(self, a: Any, b: Any, t: float) -> FloatArray:
        """The state ``t`` of the way from ``a`` to ``b`` (the space's interpolation)."""
        out = self.si.allocState()
        self.space.interpolate(a, b, t, out)
        return self.values_of(out)

    def start_states(self) -> list[FloatArray]:
        """The valid start states of the problem."""
        pis = self.getPlannerInputStates()
        found: list[FloatArray] = []
        while True:
            state = pis.nextStart()
            if state is None:
                return found
            found.append(self.values_of(state))

    def goal_states(self, ptc: Any) -> list[FloatArray]:
        """The goal states available now (all of them, for ``GoalStates``)."""
        pis = self.getPlannerInputStates()
        found: list[FloatArray] = []
        while pis.haveMoreGoalStates() and not ptc.eval():
            state = pis.nextGoal(ptc)
            if state is None:
                break
            found.append(self.values_of(state))
        return found

    def solved(self, path: Sequence[FloatArray]) -> Any:
        """Report ``path`` (values from a start to a goal) as the exact solution."""
        geometric = og.PathGeometric(self.si)
        for values in path:
            geometric.append(self.state(values))
        self.getProblemDefinition().addSolutionPath(geometric, False, 0.0, self.getName())
        return ob.PlannerStatus(ob.PlannerStatus.EXACT_SOLUTION)

    @staticmethod
    def status(kind: str) -> Any:
        """An ``ob.PlannerStatus`` by name (``TIMEOUT``, ``INVALID_START``, ...)."""
        return ob.PlannerStatus(getattr(ob.PlannerStatus, kind))
