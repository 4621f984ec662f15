"""What plan execution exchanges with the node that drives it: its settings, what it
needs to know of the world (:class:`Sensing`), and what it asks the node to do
(:data:`Directive`: run a segment, call a reparent or a change of the allowed contacts,
stop, finish), with its progress.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from tmkit.control.codes import ResultCode
from tmkit.control.segment import Segment
from tmkit.plan.model import AllowedContacts

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ExecutionSettings:
    """Tolerances (rad or m) and times (s) of a run; ``correct`` switches the workspace
    correction on (the Execute goal's ``disable_correction`` switches it off)."""

    path_tolerance: float = 0.1
    goal_tolerance: float = 0.01
    goal_time: float = 1.0
    correct: bool = True
    correction_limit: float = 0.05  # m: an object farther off than this is not grasped
    correction_ramp: float = 0.8  # fraction of an approach over which the correction blends in
    settle_velocity: float = 0.005  # finger speed counted as at rest
    settle_time: float = 0.1
    grasp_timeout: float = 3.0
    grasp_tolerance: float = 0.01  # m, object position in the hand vs the plan's
    object_timeout: float = 1.0  # s to see the object held after the reparent
    finger_gap: float = 0.002  # closed on nothing: fingers within this of fully closed
    drop_tolerance: float = (
        0.05  # m, a held object this far from where it was held has left the hand
    )
    reparent_timeout: float = 5.0


class Sensing(Protocol):
    """What the machine needs to know of the world (the node answers from its latest
    measurements)."""

    def finger(self, gripper: int) -> tuple[float, float]:
        """Measured finger position and velocity of ``gripper``."""
        ...

    def end_effector_pose(self, gripper: int) -> FloatArray:
        """``T_world_ee`` of ``gripper`` at the measured joint positions."""
        ...

    def object_pose(self, frame: str) -> FloatArray | None:
        """The measured ``T_world_object`` of ``frame``, or ``None`` (not measured)."""
        ...


@dataclass(frozen=True)
class RunSegment:
    segment: Segment


@dataclass(frozen=True)
class CallReparent:
    frame: str
    new_parent: str


@dataclass(frozen=True)
class CallContacts:
    """Tell the live scene the plan's change of the allowed contacts."""

    change: AllowedContacts


@dataclass(frozen=True)
class StopMotion:
    pass


@dataclass(frozen=True)
class Finish:
    code: ResultCode
    message: str


Directive = RunSegment | CallReparent | CallContacts | StopMotion | Finish


class Phase(enum.Enum):
    NEXT = "next"
    MOVING = "moving"
    FINGERS = "fingers"
    SETTLING = "settling"
    REPARENTING = "reparenting"
    CONTACTS = "contacts"  # waiting for the scene to take a change of the allowed contacts
    CHECKING = "checking"
    STOPPING = "stopping"
    DONE = "done"


@dataclass(frozen=True)
class Progress:
    """For feedback and the result."""

    step: int
    segment: int
    action: str
    phase: Phase
    steps_completed: int
    max_tracking_error: float
    max_workspace_error: float
