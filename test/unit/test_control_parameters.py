"""The control node's parameters: defaults are usable, and a bad value is an error
naming the parameter and what it should be."""

from __future__ import annotations

import dataclasses

import pytest
from tmkit_control.parameters import ControlParameters, check

from tmkit.control.errors import ControlError


def values(**changes):
    result = dataclasses.asdict(ControlParameters())
    result.update(changes)
    return result


def test_defaults_pass() -> None:
    assert check(values()) == ControlParameters()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (dict(rate=0.0), "parameter rate is 0.0"),
        (dict(state_timeout=float("nan")), "parameter state_timeout is nan"),
        (dict(workspace_gain=-1.0), "parameter workspace_gain is -1.0"),
        (dict(correction_ramp=1.5), "correction_ramp is above 1"),
        (dict(gripper_joints=("a",)), "gripper_joints has 1 entries for 2 end_effectors"),
        (dict(gripper_open=(0.1,)), "gripper_open has 1 entries"),
        (dict(end_effectors=()), "end_effectors is empty"),
        (dict(loop_cpu=4096), "parameter loop_cpu is 4096, this machine has"),
    ],
)
def test_bad_values(changes, message) -> None:
    with pytest.raises(ControlError, match=message):
        check(values(**changes))
