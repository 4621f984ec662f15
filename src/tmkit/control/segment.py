"""What the control loop executes: a motion with its tolerances, how its command may
deviate from the joint reference, and an optional workspace task.

A :class:`Segment` is built off the loop (when a goal arrives) and handed to the
loop whole. Its arrays are made once; the loop reads them and never allocates.

Offsets: the command ``q_c`` may differ from the joint reference ``q_ref`` by an
offset ``δ = q_c − q_ref`` that the workspace correction builds up. During a segment
with a workspace task the offset is *free* (the joint term follows the reference's
increments and the workspace term moves the end effector onto its corrected target);
during any other motion it *decays*: from its value at the segment's start to zero
along the segment's progress, so later motions run where the plan put them; or it is
*held* (the motion right after a grasp or a release, while the hand is still at the
object: moving it sideways there would drag it over the table or knock it over).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from tmkit.control.errors import ControlError
from tmkit.control.motion import Motion

FloatArray = npt.NDArray[np.float64]


class OffsetMode(enum.Enum):
    FREE = "free"  # the workspace task moves the command off the reference
    DECAY = "decay"  # back to the reference along the segment
    HOLD = "hold"  # kept as it is (e.g. lifting what was just grasped)


def smoothstep(x: float) -> float:
    """The quintic rest-to-rest ramp 10x³ − 15x⁴ + 6x⁵ on [0, 1] (clamped outside)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


@dataclass(frozen=True, eq=False)
class WorkspaceTask:
    """Put end effector ``arm`` (an index into the tracker's arms) at its plan pose
    corrected by ``C_left · T_plan · C_right``, blended in over the first ``ramp``
    fraction of the segment (0: fully from the start). ``C_left`` and ``C_right`` are
    4×4 arrays the node may overwrite while the segment runs (new measurements)."""

    arm: int
    C_left: FloatArray = field(default_factory=lambda: np.eye(4))
    C_right: FloatArray = field(default_factory=lambda: np.eye(4))
    ramp: float = 0.8

    def __post_init__(self) -> None:
        for name in ("C_left", "C_right"):
            value = np.array(getattr(self, name), dtype=np.float64)
            if value.shape != (4, 4) or not np.all(np.isfinite(value)):
                raise ControlError(f"a workspace correction {name} must be a finite 4×4")
            object.__setattr__(self, name, value)
        if not 0.0 <= self.ramp <= 1.0:
            raise ControlError(f"a workspace ramp must be in [0, 1], got {self.ramp}")

    def blend(self, progress: float) -> float:
        """How much of the correction applies at ``progress`` ∈ [0, 1]."""
        return 1.0 if self.ramp <= 0.0 else smoothstep(progress / self.ramp)

    def set_correction(self, C_left: FloatArray, C_right: FloatArray) -> None:
        """Overwrite the correction (one copy per array: atomic for the loop's reads
        under the interpreter lock)."""
        np.copyto(self.C_left, C_left)
        np.copyto(self.C_right, C_right)


@dataclass(frozen=True, eq=False)
class Segment:
    """A motion for the loop: ``path_tolerance`` and ``goal_tolerance`` (one per joint
    of the motion, rad or m; ``inf`` = not checked), ``goal_time`` (s after the
    motion's end allowed to come within the goal tolerance; ``inf`` = no limit),
    ``offset`` mode, ``task`` (or ``None``), ``arm`` (the QP to run when there is no
    task) and ``tag`` (the caller's, reported back in the loop's status)."""

    motion: Motion
    path_tolerance: FloatArray
    goal_tolerance: FloatArray
    goal_time: float = math.inf
    offset: OffsetMode = OffsetMode.DECAY
    task: WorkspaceTask | None = None
    arm: int = 0
    tag: int = 0
    #: Scratch space of the loop for this segment's tracking errors and their margins
    #: to the tolerances (one per joint).
    errors: FloatArray = field(init=False, repr=False)
    margins: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        k = len(self.motion)
        object.__setattr__(self, "errors", np.zeros(k))
        object.__setattr__(self, "margins", np.zeros(k))
        for name in ("path_tolerance", "goal_tolerance"):
            value = np.array(getattr(self, name), dtype=np.float64).reshape(-1)
            if value.shape == (1,):
                value = np.full(k, value[0])
            if value.shape != (k,) or np.any(np.isnan(value)) or np.any(value <= 0.0):
                raise ControlError(
                    f"{name} needs one positive value (or inf) per joint of the motion ({k})"
                )
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if not self.goal_time >= 0.0:
            raise ControlError(f"goal_time must be ≥ 0 (or inf), got {self.goal_time}")
        if self.task is not None and self.offset is not OffsetMode.FREE:
            object.__setattr__(self, "offset", OffsetMode.FREE)
        if self.task is not None:
            object.__setattr__(self, "arm", self.task.arm)
