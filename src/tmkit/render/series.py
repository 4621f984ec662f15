"""What the plots show: the controller's tracking error and the control loop's timing over
a run, as values built from recorded messages.

:class:`TrackingSeries` comes from ``/control/state`` (``tmkit_interfaces/ControllerState``:
the joint error is reference − feedback, rad or m; ``workspace_error`` the end-effector
position error the correction QP works on, m). :class:`LoopSeries` comes from
``/control/statistics`` (``tmkit_interfaces/LoopStatistics``: one row per reporting window,
periods in s). Times are s on the timeline's clock (0: the first picture).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


def _frozen(array: npt.NDArray[Any]) -> npt.NDArray[Any]:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class TrackingSeries:
    """Samples of the controller's state: ``times`` (n,), ``errors`` (n, joints) of
    ``joint_names`` (NaN where a sample lacks the joint), ``workspace_error`` (n,) m and
    ``holding`` (n,): no trajectory was being followed."""

    times: FloatArray
    joint_names: tuple[str, ...]
    errors: FloatArray
    workspace_error: FloatArray
    holding: BoolArray

    @property
    def max_abs_error(self) -> float:
        """The largest |error| of any joint while following a trajectory (rad or m)."""
        following = np.abs(self.errors[~self.holding])
        if following.size == 0 or np.all(np.isnan(following)):
            return 0.0
        return float(np.nanmax(following))

    @property
    def worst_joint(self) -> str:
        """The joint whose |error| was largest while following (empty without samples)."""
        following = np.abs(self.errors[~self.holding])
        if following.size == 0 or np.all(np.isnan(following)):
            return ""
        return self.joint_names[int(np.nanargmax(following) % following.shape[1])]

    @property
    def max_workspace_error(self) -> float:
        """The largest end-effector position error while following, m."""
        following = self.workspace_error[~self.holding]
        return float(following.max()) if following.size else 0.0


@dataclass(frozen=True, eq=False)
class LoopSeries:
    """One row per statistics window: its end ``times`` (n,), the achieved ``rate`` (Hz),
    loop period ``p50``/``p99``/``max`` (s), the update's ``exec_p99`` (s), ``cycles`` and
    ``overruns`` in the window; the ``target_period`` (s), the totals since the controller
    started and its ``scheduling``, as last reported."""

    times: FloatArray
    rate: FloatArray
    period_p50: FloatArray
    period_p99: FloatArray
    period_max: FloatArray
    exec_p99: FloatArray
    cycles: IntArray
    overruns: IntArray
    target_period: float
    total_cycles: int
    total_overruns: int
    scheduling: str

    @property
    def worst_p99(self) -> float:
        return float(self.period_p99.max()) if self.period_p99.size else 0.0

    @property
    def overruns_in_run(self) -> int:
        """Overruns in the windows of the run."""
        return int(self.overruns.sum())

    @property
    def cycles_in_run(self) -> int:
        return int(self.cycles.sum())


def tracking_series(times: Sequence[float], states: Sequence[Any]) -> TrackingSeries:
    """The series of decoded ControllerState messages ``states`` at ``times`` (s)."""
    names: list[str] = []
    column: dict[str, int] = {}
    for state in states:
        for name in state.joint_names:
            if name not in column:
                column[name] = len(names)
                names.append(name)
    errors = np.full((len(states), len(names)), np.nan)
    workspace = np.zeros(len(states))
    holding = np.zeros(len(states), dtype=bool)
    for row, state in enumerate(states):
        positions = list(state.error.positions)
        for name, value in zip(state.joint_names, positions, strict=False):
            errors[row, column[name]] = value
        workspace[row] = state.workspace_error
        holding[row] = bool(state.holding)
    return TrackingSeries(
        _frozen(np.array(times, dtype=np.float64)),
        tuple(names),
        _frozen(errors),
        _frozen(workspace),
        _frozen(holding),
    )


def loop_series(times: Sequence[float], windows: Sequence[Any]) -> LoopSeries:
    """The series of decoded LoopStatistics messages ``windows`` at ``times`` (s)."""

    def column(field: str, dtype: type = np.float64) -> npt.NDArray[Any]:
        return _frozen(np.array([getattr(w, field) for w in windows], dtype=dtype))

    last = windows[-1] if windows else None
    return LoopSeries(
        times=_frozen(np.array(times, dtype=np.float64)),
        rate=column("rate"),
        period_p50=column("period_p50"),
        period_p99=column("period_p99"),
        period_max=column("period_max"),
        exec_p99=column("exec_p99"),
        cycles=column("cycles", np.int64),
        overruns=column("overruns", np.int64),
        target_period=float(last.target_period) if last is not None else 0.0,
        total_cycles=int(last.total_cycles) if last is not None else 0,
        total_overruns=int(last.total_overruns) if last is not None else 0,
        scheduling=str(getattr(last, "scheduling", "")) if last is not None else "",
    )
