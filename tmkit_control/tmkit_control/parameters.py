"""The control node's parameters: declared with their defaults, read once, checked.

A value the node cannot use is a :class:`~tmkit.control.errors.ControlError` naming
the parameter and what was expected (the node then exits with status 2).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from tmkit.control.errors import ControlError


@dataclass(frozen=True)
class ControlParameters:
    rate: float = 1000.0
    scene_files: tuple[str, ...] = ()
    package_dirs: tuple[str, ...] = ()
    scene_timeout: float = 30.0
    joints: tuple[str, ...] = ()
    end_effectors: tuple[str, ...] = ("end_effector_grasp", "left_end_effector_grasp")
    gripper_joints: tuple[str, ...] = ("r_gripper_l_finger_joint", "l_gripper_l_finger_joint")
    gripper_open: tuple[float, ...] = ()
    gripper_closed: tuple[float, ...] = ()
    gripper_speed: float = 0.05
    acceleration_limit: float = 0.0
    acceleration_time: float = 0.4
    velocity_scale: float = 1.0
    state_timeout: float = 0.020
    lost_timeout: float = 1.0
    pause_time: float = 0.2
    start_tolerance: float = 0.05
    path_tolerance: float = 0.1
    goal_tolerance: float = 0.01
    goal_time_tolerance: float = 1.0
    speed_scale: float = 0.5
    workspace_gain: float = 20.0
    position_weight: float = 100.0
    orientation_weight: float = 10.0
    regularization: float = 1e-4
    correction_limit: float = 0.05
    correction_ramp: float = 0.8
    grasp_tolerance: float = 0.01
    drop_tolerance: float = 0.05
    busy_wait: float = 5e-5
    realtime_priority: int = 80
    loop_cpu: int = -1
    cpu_latency: int = 0
    switch_interval: float = 1e-4
    state_rate: float = 50.0
    statistics_period: float = 1.0
    object_poses_topic: str = "/sim/object_poses"


_POSITIVE = (
    "rate",
    "scene_timeout",
    "gripper_speed",
    "acceleration_time",
    "velocity_scale",
    "state_timeout",
    "lost_timeout",
    "pause_time",
    "start_tolerance",
    "path_tolerance",
    "goal_tolerance",
    "goal_time_tolerance",
    "speed_scale",
    "state_rate",
    "statistics_period",
    "correction_limit",
    "grasp_tolerance",
    "drop_tolerance",
    "switch_interval",
)
_NON_NEGATIVE = (
    "workspace_gain",
    "position_weight",
    "orientation_weight",
    "regularization",
    "busy_wait",
    "correction_ramp",
    "acceleration_limit",
)


def _clean_strings(value: Any) -> tuple[str, ...]:
    return tuple(str(v) for v in (value or ()) if str(v))


def declare_and_read(node: Any) -> ControlParameters:
    """Declare every parameter on ``node`` (an rclpy Node) and read them."""
    defaults = ControlParameters()
    values: dict[str, Any] = {}
    for name, default in defaults.__dict__.items():
        if isinstance(default, tuple):
            # rclpy needs a typed default for arrays: [""] for strings, [nan] for numbers.
            sample: Any = [""] if name not in ("gripper_open", "gripper_closed") else [math.nan]
            declared = list(default) if default else sample
            value = node.declare_parameter(name, declared).value
            if name in ("gripper_open", "gripper_closed"):
                values[name] = tuple(float(v) for v in value if not math.isnan(float(v)))
            elif name == "gripper_joints":
                values[name] = tuple(str(v) for v in value)
            else:
                values[name] = _clean_strings(value)
        else:
            values[name] = node.declare_parameter(name, default).value
    return check(values)


def check(values: dict[str, Any]) -> ControlParameters:
    """The parameters from raw values, checked."""
    for name in _POSITIVE:
        value = float(values[name])
        if not (math.isfinite(value) and value > 0.0):
            raise ControlError(f"parameter {name} is {value}", expected="a finite value above 0")
        values[name] = value
    for name in _NON_NEGATIVE:
        value = float(values[name])
        if not (math.isfinite(value) and value >= 0.0):
            raise ControlError(f"parameter {name} is {value}", expected="a finite value ≥ 0")
        values[name] = value
    if float(values["correction_ramp"]) > 1.0:
        raise ControlError("parameter correction_ramp is above 1", expected="a fraction in [0, 1]")
    if not values["end_effectors"]:
        raise ControlError("parameter end_effectors is empty", expected="one frame per gripper")
    if len(values["gripper_joints"]) != len(values["end_effectors"]):
        raise ControlError(
            f"parameter gripper_joints has {len(values['gripper_joints'])} entries for "
            f"{len(values['end_effectors'])} end_effectors",
            expected="one finger joint per end effector",
        )
    for name in ("gripper_open", "gripper_closed"):
        if values[name] and len(values[name]) != len(values["end_effectors"]):
            raise ControlError(
                f"parameter {name} has {len(values[name])} entries for "
                f"{len(values['end_effectors'])} end_effectors",
                expected="none (the finger joint's limits) or one per end effector",
            )
    values["realtime_priority"] = int(values["realtime_priority"])
    values["loop_cpu"] = int(values["loop_cpu"])
    values["cpu_latency"] = int(values["cpu_latency"])
    cpus = os.cpu_count() or 1
    if values["loop_cpu"] >= cpus:
        raise ControlError(
            f"parameter loop_cpu is {values['loop_cpu']}, this machine has {cpus} CPUs",
            expected=f"-1 (any CPU) or 0 to {cpus - 1}",
        )
    return ControlParameters(**values)
