"""Simulation settings: gains by pattern, offsets and start positions from parameters,
and clear errors for bad values."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from tmkit.sim import ServoGain, SimError, SimOptions
from tmkit.sim.options import default_cache_dir, parse_gains, parse_offsets, parse_positions


def test_first_matching_gain_wins() -> None:
    options = SimOptions()
    assert options.gain_for("right_s1") == ServoGain("*_s[01]", 800.0, 40.0)
    assert options.gain_for("left_w2").kp == 100.0
    assert options.gain_for("l_gripper_r_finger_joint").kp == 2000.0
    assert options.gain_for("anything_else") == ServoGain("*", 100.0, 10.0)
    with pytest.raises(SimError, match="no servo gains match joint 'x'"):
        SimOptions(gains=(ServoGain("y", 1, 1),)).gain_for("x")


def test_gains_parse_from_strings() -> None:
    assert parse_gains(["*_s? 800 40", "head_pan 50 5.5"]) == (
        ServoGain("*_s?", 800.0, 40.0),
        ServoGain("head_pan", 50.0, 5.5),
    )
    with pytest.raises(SimError, match=r"servo_gains\[1\] 'x 1' has 2 words"):
        parse_gains(["a 1 1", "x 1"])
    with pytest.raises(SimError, match="must be numbers"):
        parse_gains(["a one 1"])
    with pytest.raises(SimError, match=r"servo_gains\[0\].*kp"):
        parse_gains(["a -5 1"])


def test_offsets_and_positions_parse_with_errors_naming_the_entry() -> None:
    assert parse_offsets({"b": [0, 0, 1], "a": [0.02, 0, 0, 0, 0, 0.1]}) == (
        ("a", (0.02, 0.0, 0.0, 0.0, 0.0, 0.1)),
        ("b", (0.0, 0.0, 1.0)),
    )
    with pytest.raises(SimError, match=r"object_offsets\.a has 2 numbers"):
        parse_offsets({"a": [0.0, 1.0]})
    with pytest.raises(SimError, match=r"object_offsets\.a has 1 numbers"):
        parse_offsets({"a": 0.5})
    with pytest.raises(SimError, match="not finite"):
        parse_offsets({"a": [0.0, math.nan, 0.0]})
    assert parse_positions({"right_s1": -0.5}) == (("right_s1", -0.5),)
    with pytest.raises(SimError, match=r"start_positions\.j is inf"):
        parse_positions({"j": math.inf})
    with pytest.raises(SimError, match=r"start_positions\.j is"):
        parse_positions({"j": [1.0]})  # type: ignore[dict-item]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"timestep": 0.0}, "timestep"),
        ({"integrator": "leapfrog"}, "unknown integrator"),
        ({"object_density": -1.0}, "object_density"),
        ({"friction": (1.0, -0.1, 0.0)}, "friction"),
        ({"weld_solref": (0.001, 1.0)}, "weld_solref"),
        ({"gains": ()}, "no servo gains"),
        ({"movable_type": ""}, "movable_type"),
        ({"random_offset": math.inf}, "random_offset"),
    ],
)
def test_bad_options_are_refused(change: dict[str, object], message: str) -> None:
    with pytest.raises(SimError, match=message):
        SimOptions(**change)  # type: ignore[arg-type]


def test_cache_directory_follows_xdg(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "tmkit"
    assert SimOptions().resolved_cache_dir == tmp_path / "tmkit"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == Path.home() / ".cache" / "tmkit"
    assert SimOptions(cache_dir=tmp_path / "c").resolved_cache_dir == tmp_path / "c"
