"""Small scene graphs for the control layer's tests: a 7-joint arm with a prismatic
finger and a grasp frame (``ee``), optionally ``extra`` independent joints (to make
every joint vector wide, so any per-tick temporary array shows in tracemalloc), and
a block on a table in reach. Built from the scene layer's own values (real
kinematics, nothing mocked)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tmkit.scene import Box, Frame, Geometry, Joint, JointKind, Limits, SceneGraph
from tmkit.scene.transforms import from_translation_rpy

REPO_ROOT = Path(__file__).resolve().parents[2]
BAXTER_SCENE = REPO_ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"

#: The arm's joints: (axis, offset of the joint frame in its parent, limits)
_ARM = [
    ((0, 0, 1), (0.0, 0.0, 0.3), (-2.5, 2.5)),
    ((0, 1, 0), (0.0, 0.0, 0.1), (-2.0, 2.0)),
    ((1, 0, 0), (0.3, 0.0, 0.0), (-2.8, 2.8)),
    ((0, 1, 0), (0.1, 0.0, 0.0), (-0.1, 2.5)),
    ((1, 0, 0), (0.25, 0.0, 0.0), (-2.8, 2.8)),
    ((0, 1, 0), (0.05, 0.0, 0.0), (-1.5, 2.0)),
    ((1, 0, 0), (0.1, 0.0, 0.0), (-3.0, 3.0)),
]
ARM_JOINTS = tuple(f"j{i}" for i in range(len(_ARM)))
FINGER = "finger"
#: A configuration with the hand in front of the base, away from singularities.
ARM_HOME = np.array([0.2, 0.5, 0.1, 1.2, 0.1, 0.6, 0.0])


def arm_graph(extra: int = 0, velocity: float = 1.5) -> SceneGraph:
    """The test arm (joints ``j0``..``j6``, finger ``finger``, grasp frame ``ee``),
    a table and a block ``block`` 0.05 m wide, and ``extra`` joints ``x0``... hanging
    under the world (they move nothing the arm touches)."""
    frames = [Frame("base", "world", from_translation_rpy((0.0, 0.0, 0.5)))]
    parent = "base"
    for i, (axis, offset, (lo, hi)) in enumerate(_ARM):
        name = ARM_JOINTS[i]
        joint = Joint(JointKind.REVOLUTE, axis, name, limits=Limits(lo, hi, velocity, 50.0))
        frames.append(Frame(name, parent, from_translation_rpy(offset), joint))
        parent = name
    frames.append(Frame("hand", parent, from_translation_rpy((0.05, 0.0, 0.0))))
    frames.append(Frame("ee", "hand", from_translation_rpy((0.08, 0.0, 0.0))))
    finger = Joint(JointKind.PRISMATIC, (0, 1, 0), FINGER, limits=Limits(0.0, 0.02, 0.2, 20.0))
    frames.append(Frame(FINGER, "hand", from_translation_rpy((0.04, 0.0, 0.0)), finger))
    mimic = Joint(
        JointKind.PRISMATIC, (0, 1, 0), FINGER, multiplier=-1.0, limits=Limits(-0.02, 0.0, 0.2)
    )
    frames.append(Frame("finger_mimic", "hand", from_translation_rpy((0.04, 0.0, 0.0)), mimic))
    for i in range(extra):
        joint = Joint(JointKind.REVOLUTE, (0, 0, 1), f"x{i}", limits=Limits(-3.0, 3.0, 2.0, 10.0))
        frames.append(Frame(f"x{i}", "world", from_translation_rpy((5.0, 0.0, 0.0)), joint))
    table = Geometry(Box((1.0, 1.0, 0.02)), types=frozenset({"surface"}))
    frames.append(Frame("table", "world", from_translation_rpy((0.6, 0.0, 0.0)), None, (table,)))
    block = Geometry(Box((0.05, 0.05, 0.05)), types=frozenset({"moveable"}))
    frames.append(Frame("block", "table", from_translation_rpy((0.0, 0.2, 0.035)), None, (block,)))
    return SceneGraph.from_frames(frames)


def with_block_at(graph: SceneGraph, T_world_block: np.ndarray) -> SceneGraph:
    """``graph`` with the block moved to ``T_world_block`` (still under the table)."""
    block = graph["block"]
    T_table_block = np.linalg.inv(graph.T_world("table")) @ T_world_block
    return graph.replace(block.moved("table", T_table_block))


class ServoPlant:
    """Joints as critically damped second-order servos on the commanded position with
    the commanded velocity as feedforward (what a position-controlled robot does),
    integrated with time step ``dt``: the tests' closed loop, in process."""

    def __init__(self, q0: np.ndarray, omega: float = 120.0, dt: float = 0.001) -> None:
        self.q = np.array(q0, dtype=np.float64)
        self.v = np.zeros_like(self.q)
        self.omega, self.dt = omega, dt

    def step(self, q_command: np.ndarray, v_command: np.ndarray) -> None:
        w = self.omega
        a = w * w * (q_command - self.q) + 2.0 * w * (v_command - self.v)
        self.v += a * self.dt
        self.q += self.v * self.dt


def grasp_configuration() -> np.ndarray:
    """Arm values (7,) where the test arm's hand is over the table, to grasp there."""
    return np.array([0.1, 0.9, 0.0, 1.0, 0.0, 0.9, 0.0])


class BlockWorld:
    """The block as a real one would behave: it sits where it is until a closing
    gripper holds it (its centre within ``capture`` of the grasp frame ``ee``); then it
    moves with the hand, and the fingers stop on it (``contact`` m short of closed);
    an opening gripper lets it go. Poses are T_world_block (4×4)."""

    def __init__(
        self,
        graph: SceneGraph,
        T_world_block: np.ndarray,
        capture: float = 0.008,
        contact: float = 0.005,
    ) -> None:
        from tmkit.scene.kinematics import KinematicModel

        self.graph = graph
        self.model = KinematicModel(graph)
        self.T_world_block = np.array(T_world_block, dtype=np.float64)
        self.capture, self.contact = capture, contact
        self.finger = graph.variables.index_of(FINGER)
        self.held: np.ndarray | None = None  # T_ee_block while held

    def ee(self, q: np.ndarray) -> np.ndarray:
        return self.model.T_world("ee", q)

    def update(self, plant: ServoPlant, finger_command: float) -> None:
        q = plant.q
        T_world_ee = self.ee(q)
        closing = q[self.finger] < 0.014
        near = np.linalg.norm(self.T_world_block[:3, 3] - T_world_ee[:3, 3]) < self.capture
        if self.held is None and closing and near:
            self.held = np.linalg.inv(T_world_ee) @ self.T_world_block
        if self.held is not None:
            if q[self.finger] < self.contact:  # the fingers stop on the block
                q[self.finger], plant.v[self.finger] = self.contact, 0.0
            if finger_command > q[self.finger] + 0.001:
                self.held = None  # opening: let go
            else:
                self.T_world_block = T_world_ee @ self.held
