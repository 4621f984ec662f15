"""Tracking and loop-timing series and their plots: the largest errors count only while a
trajectory is followed, absent joints are gaps not zeros, loop totals are the windows'
sums; figures are PNGs written atomically, the same bytes for the same series."""

from __future__ import annotations

import io
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from tmkit.render.plots import loop_figure, save_png, tracking_figure
from tmkit.render.series import loop_series, tracking_series
from tmkit.render.timeline import KeyFrame, KeyKind


def _state(
    names: list[str], errors: list[float], workspace: float, holding: bool
) -> SimpleNamespace:
    return SimpleNamespace(
        joint_names=names,
        error=SimpleNamespace(positions=errors),
        workspace_error=workspace,
        holding=holding,
    )


def _window(p99: float, overruns: int, total: int) -> SimpleNamespace:
    return SimpleNamespace(
        rate=1000.0,
        period_p50=0.001,
        period_p99=p99,
        period_max=2 * p99,
        exec_p99=0.0002,
        cycles=1000,
        overruns=overruns,
        target_period=0.001,
        total_cycles=5000,
        total_overruns=total,
        scheduling="SCHED_FIFO 80",
    )


def _tracking() -> object:
    states = [
        _state(["a", "b"], [0.5, 0.0], 0.9, True),  # holding: a large error that does not count
        _state(["a", "b"], [0.01, -0.03], 0.002, False),
        _state(["a", "b", "c"], [0.02, 0.001, 0.004], 0.004, False),
        _state(["b"], [0.002], 0.001, False),
    ]
    return tracking_series([0.0, 0.5, 1.0, 1.5], states)


def test_largest_errors_count_only_while_following() -> None:
    series = _tracking()
    assert series.joint_names == ("a", "b", "c")
    assert series.max_abs_error == pytest.approx(0.03)
    assert series.worst_joint == "b"
    assert series.max_workspace_error == pytest.approx(0.004)
    # joints missing from a sample are gaps
    assert np.isnan(series.errors[0, 2]) and np.isnan(series.errors[3, 0])


def test_a_series_that_only_holds_has_no_largest_error() -> None:
    series = tracking_series([0.0], [_state(["a"], [0.4], 0.1, True)])
    assert (
        series.max_abs_error == 0.0
        and series.worst_joint == ""
        and series.max_workspace_error == 0.0
    )


def test_loop_totals_are_the_windows() -> None:
    series = loop_series(
        [1.0, 2.0, 3.0], [_window(0.0011, 0, 10), _window(0.0015, 4, 14), _window(0.0012, 1, 15)]
    )
    assert series.overruns_in_run == 5 and series.cycles_in_run == 3000
    assert series.worst_p99 == pytest.approx(0.0015)
    assert series.total_overruns == 15 and series.scheduling == "SCHED_FIFO 80"
    assert series.target_period == 0.001


def _png(figure: object, path: Path) -> bytes:
    save_png(figure, path)
    return path.read_bytes()


def test_figures_are_deterministic_pngs(tmp_path: Path) -> None:
    keys = (
        KeyFrame(0.4, KeyKind.GRASP, "PICK", "a", "g"),
        KeyFrame(1.2, KeyKind.RELEASE, "PUT", "a", "t"),
    )
    first = _png(tracking_figure(_tracking(), keys), tmp_path / "tracking.png")
    second = _png(tracking_figure(_tracking(), keys), tmp_path / "again.png")
    assert first == second
    image = Image.open(io.BytesIO(first))
    assert image.format == "PNG" and image.size == (1000, 650)
    windows = [_window(0.001 + 0.0001 * i, i % 3, i) for i in range(20)]
    loop = _png(loop_figure(loop_series(list(range(20)), windows)), tmp_path / "loop.png")
    assert Image.open(io.BytesIO(loop)).size == (1000, 650)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.png", "loop.png", "tracking.png"]


def test_a_failed_save_leaves_no_file(tmp_path: Path) -> None:
    target = tmp_path / "tracking.png"
    target.write_bytes(b"old")

    class Broken:
        def savefig(self, path: Path, format: str) -> None:
            Path(path).write_bytes(b"half")
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        save_png(Broken(), target)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["tracking.png"]
