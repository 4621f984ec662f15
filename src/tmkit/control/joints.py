"""The joints a controller drives, with their limits.

A :class:`JointSet` fixes the order of every vector the control loop handles
(measured state, reference, command): the order of the scene's configuration
variables, so a mimic joint is driven through the variable it shares. Limits:
position (``lower``/``upper``, rad or m, ±inf when unbounded), velocity (rad/s or m/s)
and acceleration (rad/s² or m/s²; URDF has none, so they come from settings).
Names are resolved to indices here, once, outside any loop.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from tmkit.control.codes import ResultCode
from tmkit.control.errors import ControlError, GoalRejectedError
from tmkit.errors import one_of
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.intp]


def _frozen(values: npt.ArrayLike, n: int, what: str) -> FloatArray:
    array = np.array(values, dtype=np.float64)
    if array.shape != (n,):
        raise ControlError(f"{what} needs {n} values, got shape {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class JointSet:
    """Controlled joints in a fixed order, with position, velocity and acceleration
    limits (arrays of one value per joint, read-only)."""

    names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    _index: Mapping[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.names)
        if n == 0:
            raise ControlError("a controller needs at least one joint")
        if len(set(self.names)) != n:
            raise ControlError(f"a joint is named twice: {' '.join(self.names)}")
        for name in ("lower", "upper", "velocity", "acceleration"):
            object.__setattr__(self, name, _frozen(getattr(self, name), n, f"{name} limits"))
        if np.any(np.isnan(self.lower)) or np.any(np.isnan(self.upper)):
            raise ControlError("position limits must not be NaN")
        if np.any(self.lower > self.upper):
            bad = self.names[int(np.argmax(self.lower > self.upper))]
            raise ControlError(f"joint '{bad}' has a lower limit above its upper limit")
        for name in ("velocity", "acceleration"):
            values = getattr(self, name)
            if not (np.all(np.isfinite(values)) and np.all(values > 0.0)):
                bad = self.names[int(np.argmax(~(np.isfinite(values) & (values > 0.0))))]
                raise ControlError(
                    f"joint '{bad}' has a {name} limit that is not positive and finite"
                )
        object.__setattr__(self, "_index", {name: i for i, name in enumerate(self.names)})

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def index_of(self, name: str) -> int:
        index = self._index.get(name)
        if index is None:
            raise GoalRejectedError(
                f"unknown joint '{name}'", ResultCode.INVALID_JOINTS, expected=one_of(self.names)
            )
        return index

    def indices(self, names: Iterable[str], what: str = "the goal") -> IndexArray:
        """Indices of ``names``; an unknown or repeated name is a rejected goal
        (``INVALID_JOINTS``) naming ``what`` holds it."""
        listed = list(names)
        unknown = [n for n in listed if n not in self._index]
        if unknown:
            raise GoalRejectedError(
                f"{what} names joint(s) the controller does not drive: {', '.join(unknown)}",
                ResultCode.INVALID_JOINTS,
                expected=one_of(self.names),
            )
        if len(set(listed)) != len(listed):
            twice = sorted({n for n in listed if listed.count(n) > 1})
            raise GoalRejectedError(
                f"{what} names joint(s) twice: {', '.join(twice)}", ResultCode.INVALID_JOINTS
            )
        return np.array([self._index[n] for n in listed], dtype=np.intp)

    def clip(self, q: FloatArray) -> FloatArray:
        """``q`` moved into the position limits (a new array)."""
        return np.clip(q, self.lower, self.upper)

    @classmethod
    def from_graph(
        cls,
        graph: SceneGraph,
        *,
        acceleration: float | Mapping[str, float] | None = None,
        acceleration_time: float | None = None,
        default_velocity: float = 1.0,
        velocity_scale: float = 1.0,
        names: Sequence[str] | None = None,
    ) -> JointSet:
        """The joints of ``graph``'s configuration variables (all, or ``names`` in that
        order). Velocity limits are the scene's (``default_velocity`` where it has none)
        times ``velocity_scale``; ``acceleration`` is one limit for all joints or one per
        name (names not listed get the value of the key ``"*"`` if present); without it,
        each joint's is its velocity limit over ``acceleration_time`` s (the motion
        layer's convention: full speed in that time)."""
        table = graph.variables
        chosen = list(table.names) if names is None else list(names)
        unknown = [n for n in chosen if n not in table]
        if unknown:
            raise ControlError(
                f"joints not in the scene: {', '.join(unknown)}", expected=one_of(table.names)
            )
        if not velocity_scale > 0.0:
            raise ControlError(f"velocity_scale must be above 0, got {velocity_scale}")
        velocity = []
        for name in chosen:
            limit = table[name].velocity
            velocity.append(
                (limit if limit is not None and math.isfinite(limit) else default_velocity)
                * velocity_scale
            )
        if acceleration is None:
            if acceleration_time is None or not acceleration_time > 0.0:
                raise ControlError(
                    "joint acceleration limits need an acceleration or an acceleration_time "
                    f"above 0, got {acceleration_time}"
                )
            accel = [v / acceleration_time for v in velocity]
        elif isinstance(acceleration, Mapping):
            missing = [n for n in chosen if n not in acceleration and "*" not in acceleration]
            if missing:
                raise ControlError(f"no acceleration limit for joint(s) {', '.join(missing)}")
            accel = [float(acceleration.get(n, acceleration.get("*", 0.0))) for n in chosen]
        else:
            accel = [float(acceleration)] * len(chosen)
        indices = table.indices(chosen)
        return cls(
            names=tuple(chosen),
            lower=table.lower[indices],
            upper=table.upper[indices],
            velocity=np.array(velocity),
            acceleration=np.array(accel),
        )
