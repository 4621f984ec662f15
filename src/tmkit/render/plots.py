"""Plots of a recorded run: the controller's tracking error and the control loop's timing.

:func:`tracking_figure`: the |error| of each joint over time (mrad or mm; the joints with
the largest errors named, the rest grey), with the times the controller held still shaded
and the key frames marked, and below it the end-effector position error the correction QP
works on (mm). :func:`loop_figure`: the loop period of each statistics window (p50, p99 and
max, ms) against the target and the overrun limit (10 % over it), the distribution of the
windows' p99, and the overruns per window, titled with the totals and the scheduling.

Figures are matplotlib :class:`~matplotlib.figure.Figure` objects drawn with the Agg
backend (no display, no pyplot state); :func:`save_png` writes one atomically.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tmkit.render.files import atomic_output
from tmkit.render.series import LoopSeries, TrackingSeries
from tmkit.render.timeline import KeyFrame, KeyKind

#: How many joints the tracking plot names in its legend.
NAMED_JOINTS = 6
KEY_COLOURS = {KeyKind.GRASP: "tab:green", KeyKind.RELEASE: "tab:orange"}
OVERRUN_MARGIN = 0.1  # LoopStatistics.msg: an overrun is a period 10 % over the target


def _figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=100, layout="constrained")


def _mark_keys(ax: Any, key_frames: Sequence[KeyFrame]) -> None:
    for key in key_frames:
        colour = KEY_COLOURS.get(key.kind)
        if colour is not None:
            ax.axvline(key.time, color=colour, linewidth=0.8, linestyle=":", zorder=1)


def _shade_holding(ax: Any, times: np.ndarray, holding: np.ndarray) -> None:
    start = None
    for i, held in enumerate(holding):
        if held and start is None:
            start = times[i]
        elif not held and start is not None:
            ax.axvspan(start, times[i], color="0.92", zorder=0, linewidth=0)
            start = None
    if start is not None and len(times):
        ax.axvspan(start, times[-1], color="0.92", zorder=0, linewidth=0)


def tracking_figure(series: TrackingSeries, key_frames: Sequence[KeyFrame]) -> Any:
    """The tracking-error figure of ``series`` (see the module docstring)."""
    figure = _figure(10.0, 6.5)
    top, bottom = figure.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    t = series.times
    errors = np.abs(series.errors) * 1000.0
    peaks = np.nan_to_num(np.nanmax(errors, axis=0, initial=0.0)) if errors.size else np.zeros(0)
    order = list(np.argsort(-peaks, kind="stable"))
    named = set(order[:NAMED_JOINTS])
    for j in order[::-1]:  # the largest last, on top
        if j in named:
            top.plot(t, errors[:, j], linewidth=1.0, label=series.joint_names[j])
        else:
            top.plot(t, errors[:, j], linewidth=0.6, color="0.6")
    for ax in (top, bottom):
        _shade_holding(ax, t, series.holding)
        _mark_keys(ax, key_frames)
        ax.grid(True, linewidth=0.3)
    worst = series.worst_joint
    top.set_title(
        f"Joint tracking error (reference − measured): max {series.max_abs_error * 1000:.2f} "
        f"mrad" + (f" ({worst})" if worst else "") + " while following; grey: holding"
    )
    top.set_ylabel("|error|, mrad (mm for prismatic)")
    if named:
        top.legend(loc="upper right", fontsize=8, ncols=2)
    bottom.plot(t, series.workspace_error * 1000.0, color="tab:purple", linewidth=1.0)
    bottom.set_title(
        f"End-effector position error: max {series.max_workspace_error * 1000:.2f} mm while "
        "following; dotted: grasps (green), releases (orange)"
    )
    bottom.set_ylabel("mm")
    bottom.set_xlabel("time, s")
    return figure


def loop_figure(series: LoopSeries) -> Any:
    """The loop-timing figure of ``series`` (see the module docstring)."""
    figure = _figure(10.0, 6.5)
    grid = figure.add_gridspec(2, 2, height_ratios=(3, 2))
    top = figure.add_subplot(grid[0, :])
    left, right = figure.add_subplot(grid[1, 0]), figure.add_subplot(grid[1, 1])
    t = series.times
    target_ms = series.target_period * 1000.0
    for values, label, colour in (
        (series.period_max, "max", "tab:red"),
        (series.period_p99, "p99", "tab:orange"),
        (series.period_p50, "p50", "tab:blue"),
    ):
        top.plot(t, values * 1000.0, marker=".", linewidth=1.0, label=label, color=colour)
    if target_ms > 0.0:
        top.axhline(target_ms, color="black", linewidth=0.8, linestyle="--", label="target")
        top.axhline(
            target_ms * (1 + OVERRUN_MARGIN),
            color="black",
            linewidth=0.8,
            linestyle=":",
            label="overrun limit",
        )
    if (
        series.period_max.size
        and target_ms > 0.0
        and series.period_max.max() * 1000 > 10 * target_ms
    ):
        top.set_yscale("log")
    rate = float(np.mean(series.rate)) if series.rate.size else 0.0
    top.set_title(
        f"Control loop period per {len(t)} statistics windows: mean rate {rate:.1f} Hz, "
        f"worst p99 {series.worst_p99 * 1000:.3f} ms ({series.scheduling or 'scheduling unknown'})"
    )
    top.set_ylabel("period, ms")
    top.set_xlabel("time, s")
    top.legend(loc="upper right", fontsize=8, ncols=5)
    top.grid(True, linewidth=0.3)
    if series.period_p99.size:
        left.hist(series.period_p99 * 1000.0, bins=min(30, max(5, len(t))), color="tab:orange")
    if target_ms > 0.0:
        left.axvline(target_ms * (1 + OVERRUN_MARGIN), color="black", linewidth=0.8, linestyle=":")
    left.set_title("p99 of the period, per window")
    left.set_xlabel("ms")
    left.set_ylabel("windows")
    right.bar(t, series.overruns, width=0.8 * _spacing(t), color="tab:red")
    fraction = series.overruns_in_run / series.cycles_in_run if series.cycles_in_run else 0.0
    right.set_title(
        f"overruns: {series.overruns_in_run} of {series.cycles_in_run} cycles "
        f"({fraction * 100:.3f} %)"
    )
    right.set_xlabel("time, s")
    right.set_ylabel("cycles over the limit")
    for ax in (left, right):
        ax.grid(True, linewidth=0.3)
    return figure


def _spacing(times: np.ndarray) -> float:
    return float(np.median(np.diff(times))) if len(times) > 1 else 1.0


def save_png(figure: Any, path: Path) -> None:
    """Write ``figure`` as a PNG at ``path``, atomically."""
    with atomic_output(path) as temporary:
        figure.savefig(temporary, format="png")
