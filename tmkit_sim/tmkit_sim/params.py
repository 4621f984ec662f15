"""The simulation node's parameters: names, defaults, checks (no ROS imports).

:func:`settings_of` turns the node's parameter values (a flat ``name → value`` mapping,
nested maps flattened with dots as ROS does: ``object_offsets.block_a``) into
:class:`NodeSettings`; every wrong value is a :class:`~tmkit.sim.errors.SimError`
naming the parameter and what was expected. ``config/sim_node.yaml`` documents each.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tmkit.errors import one_of
from tmkit.sim.errors import SimError
from tmkit.sim.options import (
    DEFAULT_GAINS,
    SimOptions,
    parse_gains,
    parse_offsets,
    parse_positions,
)

MODES = ("paced", "lockstep")

#: name -> default; the type of the default is the type the parameter must have
#: (floats also accept integers; string lists accept [""] as empty).
DEFAULTS: Mapping[str, Any] = {
    "scene_files": [""],
    "package_dirs": [""],
    "root_frame": "world",
    "scene_timeout": 30.0,
    "mode": "paced",
    "real_time_factor": 1.0,
    "joint_state_rate": 1000.0,
    "clock_rate": 1000.0,
    "object_pose_rate": 100.0,
    "status_rate": 10.0,
    "lockstep_command_timeout": 0.0,
    "command_sync_timeout": 0.0,
    "timestep": 0.001,
    "movable_type": "moveable",
    "servo_gains": [f"{g.pattern} {g.kp:g} {g.kv:g}" for g in DEFAULT_GAINS],
    "gravity_compensation": True,
    "armature": 0.01,
    "object_density": 700.0,
    "friction": [1.0, 0.005, 0.0001],
    "random_offset": 0.0,
    "seed": 0,
    "cache_dir": "",
    "render_shadows": False,
}
#: Parameters given as maps: ``PREFIX.NAME``.
MAPS = ("object_offsets", "start_positions")
#: Parameters every ROS node has.
STANDARD = ("use_sim_time", "start_type_description_service")


@dataclass(frozen=True)
class NodeSettings:
    """What the node runs with. Rates are Hz of simulated time (``status_rate``: of wall
    time); ``scene_timeout``, ``lockstep_command_timeout`` and ``command_sync_timeout``
    are wall seconds."""

    scene_files: tuple[str, ...] = ()
    package_dirs: tuple[str, ...] = ()
    root_frame: str = "world"
    scene_timeout: float = 30.0
    lockstep: bool = False
    real_time_factor: float = 1.0
    joint_state_rate: float = 1000.0
    clock_rate: float = 1000.0
    object_pose_rate: float = 100.0
    status_rate: float = 10.0
    lockstep_command_timeout: float = 0.0
    command_sync_timeout: float = 0.0
    render_shadows: bool = False
    options: SimOptions = field(default_factory=SimOptions)

    def every(self, rate: float) -> int:
        """Physics steps between publications at ``rate`` Hz of simulated time (>= 1)."""
        return max(1, round(1.0 / (rate * self.options.timestep)))


def settings_of(values: Mapping[str, Any]) -> NodeSettings:
    """The settings of parameter ``values`` (missing ones take their defaults)."""
    known = set(DEFAULTS) | set(STANDARD)
    for name in values:
        if name not in known and not any(name.startswith(f"{m}.") for m in MAPS):
            raise SimError(
                f"unknown parameter '{name}'",
                expected=one_of([*DEFAULTS, *(f"{m}.NAME" for m in MAPS)]),
            )
    get = _Reader(values)
    mode = get.string("mode")
    if mode not in MODES:
        raise SimError(f"parameter mode is '{mode}'", expected="one of: " + ", ".join(MODES))
    cache_dir = get.string("cache_dir")
    try:
        options = SimOptions(
            timestep=get.positive("timestep"),
            movable_type=get.string("movable_type"),
            armature=get.number("armature"),
            gains=parse_gains(get.strings("servo_gains")),
            gravity_compensation=get.boolean("gravity_compensation"),
            object_density=get.positive("object_density"),
            friction=get.triple("friction"),
            object_offsets=parse_offsets(get.map_of("object_offsets")),
            random_offset=get.number("random_offset"),
            seed=get.integer("seed"),
            start_positions=parse_positions(get.map_of("start_positions")),
            cache_dir=Path(cache_dir).expanduser() if cache_dir else None,
        )
    except SimError as error:
        raise SimError(f"bad parameter: {error.message}", expected=error.expected) from None
    settings = NodeSettings(
        scene_files=get.strings("scene_files"),
        package_dirs=get.strings("package_dirs"),
        root_frame=get.string("root_frame"),
        scene_timeout=get.positive("scene_timeout"),
        lockstep=mode == "lockstep",
        real_time_factor=get.positive("real_time_factor"),
        joint_state_rate=get.positive("joint_state_rate"),
        clock_rate=get.positive("clock_rate"),
        object_pose_rate=get.positive("object_pose_rate"),
        status_rate=get.positive("status_rate"),
        lockstep_command_timeout=get.number("lockstep_command_timeout"),
        command_sync_timeout=get.number("command_sync_timeout"),
        render_shadows=get.boolean("render_shadows"),
        options=options,
    )
    if not settings.root_frame:
        raise SimError("parameter root_frame is empty", expected="a frame name, e.g. world")
    return settings


class _Reader:
    """Typed access to parameter values, with errors naming the parameter."""

    def __init__(self, values: Mapping[str, Any]) -> None:
        self.values = values

    def raw(self, name: str) -> Any:
        return self.values.get(name, DEFAULTS.get(name))

    def fail(self, name: str, value: Any, expected: str) -> SimError:
        return SimError(f"parameter {name} is {value!r}", expected=expected)

    def number(self, name: str) -> float:
        value = self.raw(name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(name, value, "a number")
        if not math.isfinite(float(value)) or float(value) < 0:
            raise self.fail(name, value, "a finite number >= 0")
        return float(value)

    def positive(self, name: str) -> float:
        value = self.number(name)
        if value <= 0:
            raise self.fail(name, value, "a number > 0")
        return value

    def integer(self, name: str) -> int:
        value = self.raw(name)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(name, value, "an integer")
        return value

    def boolean(self, name: str) -> bool:
        value = self.raw(name)
        if not isinstance(value, bool):
            raise self.fail(name, value, "true or false")
        return value

    def string(self, name: str) -> str:
        value = self.raw(name)
        if not isinstance(value, str):
            raise self.fail(name, value, "a string")
        return value

    def strings(self, name: str) -> tuple[str, ...]:
        value = self.raw(name)
        if not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value):
            raise self.fail(name, value, "a list of strings")
        return tuple(v for v in value if v)

    def triple(self, name: str) -> tuple[float, float, float]:
        value = self.raw(name)
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise self.fail(name, value, "3 numbers")
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            raise self.fail(name, value, "3 numbers")
        return (float(value[0]), float(value[1]), float(value[2]))

    def map_of(self, prefix: str) -> dict[str, Any]:
        """``prefix.NAME`` parameters as NAME → value (numbers or lists of numbers)."""
        result: dict[str, Any] = {}
        for name, value in self.values.items():
            if name.startswith(f"{prefix}."):
                key = name[len(prefix) + 1 :]
                numbers = value if isinstance(value, list | tuple) else [value]
                if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in numbers):
                    raise self.fail(name, value, "numbers")
                result[key] = value if isinstance(value, list | tuple) else float(value)
        return result
