"""The simulation node's parameters (ROS-free): defaults, flattened maps, and errors
naming the parameter for wrong types, values and unknown names."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from tmkit_sim.params import DEFAULTS, settings_of

from tmkit.sim import ServoGain, SimError

CONFIG = Path(__file__).resolve().parents[2] / "config" / "sim_node.yaml"


def test_defaults() -> None:
    settings = settings_of({})
    assert settings.scene_files == () and not settings.lockstep
    assert settings.every(settings.joint_state_rate) == 1
    assert settings.every(settings.object_pose_rate) == 10
    assert settings.options.gains[0] == ServoGain("*_s[01]", 800.0, 40.0)
    assert settings.options.cache_dir is None


def test_the_shipped_yaml_is_the_defaults() -> None:
    values = yaml.safe_load(CONFIG.read_text())["sim"]["ros__parameters"]
    assert set(values) <= set(DEFAULTS)
    assert settings_of(values) == settings_of({})


def test_maps_mode_and_lists() -> None:
    settings = settings_of(
        {
            "mode": "lockstep",
            "scene_files": ["a.robray", ""],
            "object_offsets.block_a": [0.02, 0.0, 0.0],
            "start_positions.right_s1": -0.5,
            "start_positions.right_e1": 1,
            "servo_gains": ["* 10 1"],
            "seed": 3,
            "cache_dir": "~/x",
            "clock_rate": 100,
        }
    )
    assert settings.lockstep and settings.scene_files == ("a.robray",)
    assert settings.options.object_offsets == (("block_a", (0.02, 0.0, 0.0)),)
    assert settings.options.start_positions == (("right_e1", 1.0), ("right_s1", -0.5))
    assert settings.options.gains == (ServoGain("*", 10.0, 1.0),)
    assert settings.options.cache_dir == Path("~/x").expanduser()
    assert settings.every(settings.clock_rate) == 10


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"mode": "fast"}, "mode is 'fast'"),
        ({"lockstp": True}, "unknown parameter 'lockstp'"),
        ({"seed": 1.5}, "seed is 1.5"),
        ({"timestep": -1.0}, "timestep is -1.0"),
        ({"gravity_compensation": "yes"}, "gravity_compensation is 'yes'"),
        ({"friction": [1.0, 0.0]}, "friction"),
        ({"object_offsets.block_a": [0.1]}, "object_offsets.block_a has 1 numbers"),
        ({"object_offsets.block_a": ["x"]}, "object_offsets.block_a"),
        ({"servo_gains": ["* 10"]}, r"servo_gains\[0\]"),
        ({"joint_state_rate": 0.0}, "joint_state_rate"),
        ({"root_frame": ""}, "root_frame is empty"),
        ({"scene_files": "a.robray"}, "scene_files is 'a.robray'"),
    ],
)
def test_bad_values_name_the_parameter(values: dict[str, object], message: str) -> None:
    with pytest.raises(SimError, match=message):
        settings_of(values)


def test_unknown_parameter_lists_the_known_ones() -> None:
    with pytest.raises(SimError) as error:
        settings_of({"lockstp": True})
    assert "lockstep_command_timeout" in str(error.value) or "mode" in str(error.value)
