"""Settings of the simulation: physics, servos, objects, perturbation and the mesh cache.

:class:`SimOptions` is a frozen value; :func:`parse_gains`, :func:`parse_offsets` and
:func:`parse_positions` turn the node's parameters (strings, name → numbers mappings) into
its fields, raising :class:`~tmkit.sim.errors.SimError` that names the parameter entry
and says what was expected.

Servo gains are matched to joint names with shell patterns (:mod:`fnmatch`), first match
wins; the defaults are those measured for the Baxter (kp in N·m/rad or N/m, kv in
N·m·s/rad or N·s/m), with a fallback for any other joint.
"""

from __future__ import annotations

import fnmatch
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from tmkit.sim.errors import SimError


@dataclass(frozen=True)
class ServoGain:
    """Position-servo gains for joints whose name matches ``pattern`` (fnmatch)."""

    pattern: str
    kp: float
    kv: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.kp) and self.kp > 0.0):
            raise SimError(f"servo gain kp of '{self.pattern}' is {self.kp}", expected="kp > 0")
        if not (math.isfinite(self.kv) and self.kv >= 0.0):
            raise SimError(f"servo gain kv of '{self.pattern}' is {self.kv}", expected="kv >= 0")

    def matches(self, joint: str) -> bool:
        return fnmatch.fnmatchcase(joint, self.pattern)


#: Gains held the Baxter's untucked pose within 1e-4 rad with gravity compensation
#: (shoulders, elbows, wrists); the fingers and the head get stiff, damped servos; any
#: other joint the fallback.
DEFAULT_GAINS: tuple[ServoGain, ...] = (
    ServoGain("*_s[01]", 800.0, 40.0),
    ServoGain("*_e[01]", 600.0, 30.0),
    ServoGain("*_w[01]", 200.0, 8.0),
    ServoGain("*_w2", 100.0, 4.0),
    ServoGain("*_finger_joint", 2000.0, 20.0),
    ServoGain("head_pan", 100.0, 10.0),
    ServoGain("*", 100.0, 10.0),
)


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/tmkit`` (or ``~/.cache/tmkit``): converted meshes and models."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tmkit"


@dataclass(frozen=True)
class SimOptions:
    """How the scene becomes a MuJoCo model and how it is simulated.

    ``timestep`` s; ``armature`` (kg·m² or kg) added to every joint; ``gains`` the servo
    gains (first matching pattern wins); ``gravity_compensation`` cancels gravity on the
    robot's links (the objects keep their weight); ``object_density`` and
    ``link_density`` (kg/m³) give masses to objects and to links without URDF inertia;
    ``friction`` sliding, torsional, rolling coefficients of objects; ``weld_solref``
    (time constant s, damping ratio) of the grasp welds; ``object_offsets`` (object →
    dx, dy, dz m in root axes [, roll, pitch, yaw rad about the object's axes]) and
    ``random_offset`` (m, uniform in x and y, drawn with ``seed``) perturb where objects
    start; ``start_positions`` overrides start values of variables (rad or m);
    ``cache_dir`` holds converted meshes and compiled models (``None``: the default).
    """

    timestep: float = 0.001
    integrator: str = "implicitfast"
    movable_type: str = "moveable"
    armature: float = 0.01
    gains: tuple[ServoGain, ...] = DEFAULT_GAINS
    gravity_compensation: bool = True
    object_density: float = 700.0
    link_density: float = 1000.0
    friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    weld_solref: tuple[float, float] = (0.002, 1.0)
    object_offsets: tuple[tuple[str, tuple[float, ...]], ...] = ()
    random_offset: float = 0.0
    seed: int = 0
    start_positions: tuple[tuple[str, float], ...] = ()
    cache_dir: Path | None = None
    max_image_size: tuple[int, int] = (1920, 1080)

    def __post_init__(self) -> None:
        _positive("timestep", self.timestep)
        if self.integrator not in INTEGRATORS:
            raise SimError(
                f"unknown integrator '{self.integrator}'",
                expected="one of: " + ", ".join(INTEGRATORS),
            )
        _non_negative("armature", self.armature)
        _positive("object_density", self.object_density)
        _positive("link_density", self.link_density)
        _non_negative("random_offset", self.random_offset)
        if len(self.friction) != 3 or not all(math.isfinite(f) and f >= 0 for f in self.friction):
            raise SimError(f"friction is {self.friction}", expected="3 numbers >= 0")
        if not (self.weld_solref[0] >= 2 * self.timestep and self.weld_solref[1] > 0):
            raise SimError(
                f"weld_solref is {self.weld_solref}",
                expected=f"a time constant >= 2 timesteps ({2 * self.timestep} s) and a "
                "damping ratio > 0",
            )
        if not self.gains:
            raise SimError("no servo gains given", expected="at least one 'PATTERN KP KV'")
        if not self.movable_type:
            raise SimError("movable_type is empty", expected="a geometry type, e.g. moveable")

    @property
    def resolved_cache_dir(self) -> Path:
        return self.cache_dir if self.cache_dir is not None else default_cache_dir()

    def gain_for(self, joint: str) -> ServoGain:
        """The gains of ``joint``: the first pattern that matches (``SimError`` if none)."""
        for gain in self.gains:
            if gain.matches(joint):
                return gain
        raise SimError(
            f"no servo gains match joint '{joint}'",
            expected="a pattern for it in the gains (e.g. '* 100 10' as the last entry)",
        )


INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise SimError(f"{name} is {value}", expected=f"{name} > 0")


def _non_negative(name: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0.0):
        raise SimError(f"{name} is {value}", expected=f"{name} >= 0")


def parse_gains(entries: Sequence[str], field: str = "servo_gains") -> tuple[ServoGain, ...]:
    """Gains from strings ``"PATTERN KP KV"`` (e.g. ``"*_s[01] 800 40"``), in order."""
    gains = []
    for index, entry in enumerate(entries):
        words = entry.split()
        where = f"{field}[{index}] '{entry}'"
        if len(words) != 3:
            raise SimError(f"{where} has {len(words)} words", expected="'PATTERN KP KV'")
        try:
            kp, kv = float(words[1]), float(words[2])
        except ValueError:
            raise SimError(
                f"{where}: KP and KV must be numbers", expected="'PATTERN KP KV'"
            ) from None
        try:
            gains.append(ServoGain(words[0], kp, kv))
        except SimError as error:
            raise SimError(f"{where}: {error.message}", expected=error.expected) from None
    return tuple(gains)


def parse_offsets(
    offsets: Mapping[str, Sequence[float]], field: str = "object_offsets"
) -> tuple[tuple[str, tuple[float, ...]], ...]:
    """Object offsets: each 3 numbers (dx, dy, dz m) or 6 (+ roll, pitch, yaw rad)."""
    result = []
    for name in sorted(offsets):
        given = offsets[name]
        if isinstance(given, int | float):
            given = [given]
        values = tuple(float(v) for v in given)
        if len(values) not in (3, 6):
            raise SimError(
                f"{field}.{name} has {len(values)} numbers",
                expected="[dx, dy, dz] in m, or [dx, dy, dz, roll, pitch, yaw] (m, rad)",
            )
        if not all(math.isfinite(v) for v in values):
            raise SimError(
                f"{field}.{name} is not finite: {list(values)}", expected="finite numbers"
            )
        result.append((name, values))
    return tuple(result)


def parse_positions(
    positions: Mapping[str, float], field: str = "start_positions"
) -> tuple[tuple[str, float], ...]:
    """Start values of variables (rad or m), each finite."""
    result = []
    for name in sorted(positions):
        given = positions[name]
        if isinstance(given, bool) or not isinstance(given, int | float):
            raise SimError(f"{field}.{name} is {given!r}", expected="a number (rad or m)")
        value = float(given)
        if not math.isfinite(value):
            raise SimError(f"{field}.{name} is {value}", expected="a finite number (rad or m)")
        result.append((name, value))
    return tuple(result)
