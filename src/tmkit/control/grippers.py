"""Grippers: which finger joint opens and closes which end effector, and which frames a
gripper carries (so a reparent under one of them is a grasp).

A frame is *carried* by a gripper when its nearest moving ancestor (not counting the
gripper's own fingers) is that of the gripper's end-effector frame: for the Baxter's
right hand, ``end_effector_grasp``, ``right_gripper`` and ``right_hand`` all hang
rigidly under joint ``right_w2``. Positions in m (prismatic fingers) or rad.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from tmkit.control.errors import ControlError
from tmkit.errors import one_of
from tmkit.scene.graph import SceneGraph


@dataclass(frozen=True)
class Gripper:
    """End-effector frame, the finger variable, its open and closed positions, and the
    finger speed used to open and close (m/s or rad/s)."""

    end_effector: str
    joint: str
    open_position: float
    closed_position: float
    speed: float = 0.05

    def __post_init__(self) -> None:
        if self.open_position == self.closed_position:
            raise ControlError(f"gripper '{self.end_effector}': open and closed are equal")
        if not self.speed > 0.0:
            raise ControlError(f"gripper '{self.end_effector}': speed must be above 0")

    @property
    def travel(self) -> float:
        return abs(self.open_position - self.closed_position)


def _carrier(graph: SceneGraph, name: str, fingers: frozenset[str]) -> str:
    """The nearest frame at or above ``name`` with a joint that is not a finger
    (the root when there is none)."""
    for frame_name in (name, *graph.ancestors(name)):
        if frame_name == graph.root:
            break
        joint = graph[frame_name].joint
        if joint is not None and joint.variable not in fingers:
            return frame_name
    return graph.root


class GripperSet:
    """The grippers of a controller, resolved against a scene graph."""

    def __init__(self, grippers: Sequence[Gripper], graph: SceneGraph) -> None:
        self.grippers = tuple(grippers)
        for gripper in self.grippers:
            if gripper.end_effector not in graph:
                raise ControlError(
                    f"gripper end effector '{gripper.end_effector}' is not in the scene",
                    expected=one_of(graph.names()),
                )
            if gripper.joint not in graph.variables:
                raise ControlError(
                    f"gripper joint '{gripper.joint}' is not a variable of the scene",
                    expected=one_of(graph.variables.names),
                )
        self._fingers = frozenset(g.joint for g in self.grippers)

    def __len__(self) -> int:
        return len(self.grippers)

    def __getitem__(self, index: int) -> Gripper:
        return self.grippers[index]

    def carrying(self, graph: SceneGraph, frame: str) -> int | None:
        """The index of the gripper that carries ``frame`` in ``graph``, or ``None``."""
        if frame == graph.root or frame not in graph:
            return None
        carrier = _carrier(graph, frame, self._fingers)
        if carrier == graph.root:
            return None
        for i, gripper in enumerate(self.grippers):
            if gripper.end_effector in graph and (
                _carrier(graph, gripper.end_effector, self._fingers) == carrier
            ):
                return i
        return None
