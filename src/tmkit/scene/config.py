"""Configurations: values of the scene's variables, kept apart from the graph.

A :class:`VariableTable` lists the variables of a scene once, in a fixed order, with
their limits and a name→index table. A :class:`Configuration` is a table plus a
read-only vector of values in that order (rad for revolute joints, m for prismatic).
Resolve names to indices once (:meth:`VariableTable.indices`) and index vectors in hot
loops; never look names up per sample.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame

Vector = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Variable:
    """A configuration variable: its limits (``lower``/``upper`` in rad or m, ±inf when
    unbounded; ``velocity``/``effort`` ``None`` when unknown)."""

    name: str
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float | None = None
    effort: float | None = None

    @property
    def default(self) -> float:
        """The start value: 0 moved into the limits."""
        return min(max(0.0, self.lower), self.upper)


class VariableTable:
    """The variables of a scene in a fixed order, with a name→index table."""

    __slots__ = ("_index", "_variables", "lower", "upper")

    def __init__(self, variables: Iterable[Variable]) -> None:
        self._variables = tuple(variables)
        index = {v.name: i for i, v in enumerate(self._variables)}
        if len(index) != len(self._variables):
            names = [v.name for v in self._variables]
            twice = sorted({n for n in names if names.count(n) > 1})
            raise SceneError(f"variables listed twice: {', '.join(twice)}")
        self._index = MappingProxyType(index)
        self.lower = np.array([v.lower for v in self._variables], dtype=np.float64)
        self.upper = np.array([v.upper for v in self._variables], dtype=np.float64)
        self.lower.flags.writeable = False
        self.upper.flags.writeable = False

    @property
    def variables(self) -> tuple[Variable, ...]:
        return self._variables

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self._variables)

    @property
    def index(self) -> Mapping[str, int]:
        """Name → position in every configuration vector of this table."""
        return self._index

    def __len__(self) -> int:
        return len(self._variables)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> Variable:
        return self._variables[self.index_of(name)]

    def index_of(self, name: str) -> int:
        """The position of variable ``name`` (``SceneError`` listing the names if unknown)."""
        try:
            return self._index[name]
        except KeyError:
            raise SceneError(
                f"unknown configuration variable '{name}'", expected=one_of(self._index)
            ) from None

    def indices(self, names: Sequence[str]) -> npt.NDArray[np.intp]:
        """Positions of ``names``, resolved once for use in loops."""
        return np.array([self.index_of(n) for n in names], dtype=np.intp)

    def default(self) -> Configuration:
        """Every variable at 0, moved into its limits."""
        return Configuration(self, np.array([v.default for v in self._variables]))

    def configuration(self, values: Mapping[str, float] | npt.ArrayLike) -> Configuration:
        """A configuration from a vector in table order, or from name → value (variables
        not named keep their default)."""
        if isinstance(values, Mapping):
            return self.default().with_values(values)
        vector = np.array(values, dtype=np.float64)
        if vector.shape != (len(self),):
            raise SceneError(
                f"a configuration of this scene has {len(self)} values, not {vector.size}",
                expected=f"values for: {', '.join(self.names)}",
            )
        return Configuration(self, vector)

    def within_limits(self, vector: npt.ArrayLike, tolerance: float = 0.0) -> bool:
        """Whether every value of ``vector`` (table order) is within its limits."""
        q = np.asarray(vector, dtype=np.float64)
        return bool(np.all(q >= self.lower - tolerance) and np.all(q <= self.upper + tolerance))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, VariableTable):
            return NotImplemented
        return self is other or self._variables == other._variables

    def __hash__(self) -> int:
        return hash(self._variables)

    def __repr__(self) -> str:
        return f"VariableTable({', '.join(self.names)})"


class Configuration:
    """Values of every variable of a :class:`VariableTable` (immutable)."""

    __slots__ = ("table", "vector")

    def __init__(self, table: VariableTable, vector: npt.ArrayLike) -> None:
        array = np.array(vector, dtype=np.float64)
        array.flags.writeable = False
        self.table = table
        self.vector: Vector = array

    def __getitem__(self, name: str) -> float:
        return float(self.vector[self.table.index_of(name)])

    def get(self, name: str, default: float = 0.0) -> float:
        index = self.table.index.get(name)
        return default if index is None else float(self.vector[index])

    def with_values(self, values: Mapping[str, float]) -> Configuration:
        """A copy with the named variables set (``SceneError`` for an unknown name)."""
        vector = self.vector.copy()
        for name, value in values.items():
            vector[self.table.index_of(name)] = float(value)
        return Configuration(self.table, vector)

    def with_vector_at(self, indices: npt.ArrayLike, values: npt.ArrayLike) -> Configuration:
        """A copy with ``vector[indices] = values`` (indices from ``table.indices``)."""
        vector = self.vector.copy()
        vector[np.asarray(indices, dtype=np.intp)] = values
        return Configuration(self.table, vector)

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.table.names, (float(v) for v in self.vector), strict=True))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Configuration):
            return NotImplemented
        return self.table == other.table and np.array_equal(self.vector, other.vector)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v:.4g}" for k, v in list(self.as_dict().items())[:6])
        more = ", ..." if len(self.table) > 6 else ""
        return f"Configuration({shown}{more})"


def variables_of(frames: Iterable[Frame]) -> VariableTable:
    """The variables of ``frames`` in order of first use by a joint. A variable shared
    by several joints (mimics) gets the intersection of their limits, each joint's
    limits converted through its multiplier and offset."""
    found: dict[str, Variable] = {}
    for frame in frames:
        joint = frame.joint
        if joint is None:
            continue
        lower, upper, velocity, effort = -math.inf, math.inf, None, None
        if joint.limits is not None and joint.multiplier != 0.0:
            m, o = joint.multiplier, joint.offset
            a, b = (joint.limits.lower - o) / m, (joint.limits.upper - o) / m
            lower, upper = min(a, b) + 0.0, max(a, b) + 0.0  # no -0.0
            if joint.limits.velocity is not None:
                velocity = joint.limits.velocity / abs(m)
            effort = joint.limits.effort
        old = found.get(joint.variable)
        if old is not None:
            lower, upper = max(lower, old.lower), min(upper, old.upper)
            velocity = _min_known(velocity, old.velocity)
            effort = _min_known(effort, old.effort)
            if lower > upper:
                raise SceneError(
                    f"joints sharing variable '{joint.variable}' have limits with no common "
                    f"value (frame '{frame.name}')",
                    location=frame.origin,
                    expected="overlapping limits",
                )
        found[joint.variable] = Variable(joint.variable, lower, upper, velocity, effort)
    return VariableTable(found.values())


def _min_known(a: float | None, b: float | None) -> float | None:
    if a is None:
        return b
    if b is None:
        return a
    return min(a, b)
