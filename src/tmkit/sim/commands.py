"""Joint commands by name (``sensor_msgs/JointState`` on ``/joint_commands``) turned into
servo targets per configuration variable, checked.

A command names joints and gives a position for each (rad or m) and, optionally, a
velocity for each (rad/s or m/s, fed forward). Names are the scene's joint names: a
joint named like its variable sets that variable; a mimic joint (e.g. the Baxter's
``r_gripper_r_finger_joint``) sets the variable it follows through its multiplier and
offset, unless the same command also names that variable, which then wins. Joints the
command does not name keep their targets (and get no feed-forward velocity).

A command with a mismatched number of positions or velocities, or a value that is not
finite, is refused whole (:class:`CommandError`); names the scene does not know are
ignored and reported, so the node can warn about them. Names resolve once per distinct
list of names (controllers send the same list every tick).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.scene.graph import SceneGraph
from tmkit.sim.errors import SimError

FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.intp]

#: Distinct name lists kept resolved (a controller uses one or two).
RESOLVED_LISTS = 16


class CommandError(SimError):
    """A command that cannot be applied at all (its values or their count are wrong)."""


@dataclass(frozen=True, eq=False)
class ResolvedNames:
    """Where the entries of one name list go: entry ``entries[k]`` sets variable
    ``variables[k]`` to ``(value − offset[k]) · scale[k]``; ``unknown`` names are ignored."""

    entries: IndexArray
    variables: IndexArray
    scale: FloatArray
    offset: FloatArray
    unknown: tuple[str, ...]


@dataclass(frozen=True)
class CommandOutcome:
    """What a command did: names ignored as unknown, variables whose target it put
    outside their limits (the simulation clamps them)."""

    unknown: tuple[str, ...]
    out_of_limits: tuple[str, ...]


class CommandDecoder:
    """Decodes commands for the joints of ``graph`` (see the module docstring)."""

    def __init__(self, graph: SceneGraph) -> None:
        self._variables = graph.variables
        # joint name -> (variable index, multiplier, offset); variables map to themselves
        self._joints: dict[str, tuple[int, float, float]] = {}
        for frame in graph.frames():
            joint = frame.joint
            if joint is not None and joint.multiplier != 0.0:
                index = self._variables.index[joint.variable]
                self._joints[frame.name] = (index, joint.multiplier, joint.offset)
        for name, index in self._variables.index.items():
            self._joints[name] = (index, 1.0, 0.0)
        self._resolved: dict[tuple[str, ...], ResolvedNames] = {}

    @property
    def names(self) -> tuple[str, ...]:
        """Every name a command may use (variables and the joints that follow them)."""
        return tuple(sorted(self._joints))

    def resolve(self, names: Sequence[str]) -> ResolvedNames:
        key = tuple(names)
        found = self._resolved.get(key)
        if found is not None:
            return found
        direct, derived, unknown = [], [], []
        for k, name in enumerate(key):
            target = self._joints.get(name)
            if target is None:
                unknown.append(name)
            elif name in self._variables.index:
                direct.append((k, *target))
            else:
                derived.append((k, *target))
        # mimic-derived entries first, so a variable named directly overrides them
        ordered = derived + direct
        resolved = ResolvedNames(
            entries=np.array([e[0] for e in ordered], dtype=np.intp),
            variables=np.array([e[1] for e in ordered], dtype=np.intp),
            scale=np.array([1.0 / e[2] for e in ordered], dtype=np.float64),
            offset=np.array([e[3] for e in ordered], dtype=np.float64),
            unknown=tuple(unknown),
        )
        if len(self._resolved) >= RESOLVED_LISTS:
            self._resolved.pop(next(iter(self._resolved)))
        self._resolved[key] = resolved
        return resolved

    def apply(
        self,
        names: Sequence[str],
        positions: Sequence[float],
        velocities: Sequence[float],
        targets: FloatArray,
        target_velocities: FloatArray,
    ) -> CommandOutcome:
        """Write the command into ``targets`` (per variable; unnamed ones unchanged) and
        ``target_velocities`` (unnamed ones 0). :class:`CommandError` leaves both as
        they were."""
        count = len(names)
        if len(positions) != count:
            raise CommandError(
                f"the command names {count} joints but gives {len(positions)} positions",
                expected="one position per name",
            )
        if len(velocities) not in (0, count):
            raise CommandError(
                f"the command names {count} joints but gives {len(velocities)} velocities",
                expected="no velocities, or one per name",
            )
        p = np.asarray(positions, dtype=np.float64)
        v = np.asarray(velocities, dtype=np.float64) if len(velocities) else None
        bad = ~np.isfinite(p) if v is None else ~(np.isfinite(p) & np.isfinite(v))
        if bad.any():
            shown = ", ".join(
                f"{names[k]}={positions[k]}"
                + (f" (velocity {velocities[k]})" if v is not None else "")
                for k in np.flatnonzero(bad)[:8]
            )
            raise CommandError(
                f"the command has values that are not finite: {shown}",
                expected="finite positions (rad or m) and velocities",
            )
        resolved = self.resolve(names)
        values = (p[resolved.entries] - resolved.offset) * resolved.scale
        targets[resolved.variables] = values
        target_velocities[:] = 0.0
        if v is not None:
            target_velocities[resolved.variables] = v[resolved.entries] * resolved.scale
        lower, upper = self._variables.lower, self._variables.upper
        outside = (values < lower[resolved.variables] - 1e-9) | (
            values > upper[resolved.variables] + 1e-9
        )
        return CommandOutcome(
            unknown=resolved.unknown,
            out_of_limits=tuple(self._variables.names[int(i)] for i in resolved.variables[outside]),
        )
