"""A mutable, real-time view of a scene graph: forward kinematics of every frame into
preallocated arrays, with no allocation per call.

Everything that depends on names or the tree is resolved once, at construction, into
index arrays: the joint of each frame that carries it, the constant transform from
that joint to the frame, and the joints grouped by depth (so each depth is one
batched matrix product). :meth:`RealtimeKinematics.update` then runs a fixed sequence
of numpy operations that all write into arrays made at construction.

After ``update(q)``, ``T_world[i]`` is ``T_world_frame`` of frame ``names[i]`` (the
order of ``graph.order``). The object is not thread-safe: one per thread (it is what
an execution loop owns).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import JointKind
from tmkit.scene.graph import SceneGraph


def _skew(axis: tuple[float, float, float]) -> npt.NDArray[np.float64]:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class RealtimeKinematics:
    """Preallocated forward kinematics of all frames of one graph."""

    def __init__(self, graph: SceneGraph) -> None:
        self.graph = graph
        self.variables = graph.variables
        self.names: tuple[str, ...] = graph.order
        self.index = {name: i for i, name in enumerate(self.names)}
        frames = [graph[name] for name in self.names]
        # Joints ordered by depth (number of joints above them), so each depth is a slice.
        depth: dict[str, int] = {graph.root: 0}
        carrier: dict[str, str] = {graph.root: graph.root}  # nearest joint at or above
        T_carrier: dict[str, npt.NDArray[np.float64]] = {graph.root: np.eye(4)}
        joint_names: list[str] = []
        for frame in frames:
            above = carrier[frame.parent]
            T_above_frame = T_carrier[frame.parent] @ frame.T_parent_frame
            if frame.joint is not None:
                joint_names.append(frame.name)
                depth[frame.name] = depth[above] + 1
                carrier[frame.name], T_carrier[frame.name] = frame.name, np.eye(4)
                T_carrier[f"{frame.name}\0zero"] = T_above_frame  # carrier -> joint at 0
            else:
                carrier[frame.name], T_carrier[frame.name] = above, T_above_frame
        joint_names.sort(key=lambda name: depth[name])  # stable: keeps frame order
        J = len(joint_names)
        joint_row = {name: i for i, name in enumerate(joint_names)}
        joint_row[graph.root] = J  # the extra last row of joint poses: the identity
        joints = [graph[name].joint for name in joint_names]
        # Constant data of the joints, in joint-row order.
        self._A = np.array([T_carrier[f"{n}\0zero"] for n in joint_names]).reshape(J, 4, 4)
        self._carrier_of_joint = np.array(
            [joint_row[carrier[graph[n].parent]] for n in joint_names], dtype=np.intp
        )
        # The joint motion M = I + sin(a) K + (1 - cos(a)) K² + d P, as 4×4 blocks: K the
        # axis's cross-product matrix (revolute), P the axis in the translation column
        # (prismatic). Every operation below works on equal-shaped contiguous arrays.
        self._K = np.zeros((J, 4, 4))
        self._K2 = np.zeros((J, 4, 4))
        self._P = np.zeros((J, 4, 4))
        for i, joint in enumerate(joints):
            if joint is None:
                continue
            if joint.kind == JointKind.REVOLUTE:
                skew = _skew(joint.axis)
                self._K[i, :3, :3] = skew
                self._K2[i, :3, :3] = skew @ skew
            else:
                self._P[i, :3, 3] = joint.axis
        self._variable = np.array(
            [self.variables.index_of(j.variable) for j in joints if j is not None], dtype=np.intp
        )
        self._multiplier = np.array([j.multiplier for j in joints if j is not None])
        self._offset = np.array([j.offset for j in joints if j is not None])
        self._spread = np.repeat(np.arange(J, dtype=np.intp), 16)  # value i -> 16 entries
        # Every frame: the joint row that carries it and the constant transform from it.
        self._frame_carrier = np.array([joint_row[carrier[n]] for n in self.names], dtype=np.intp)
        self._C = np.array([T_carrier[n] for n in self.names]).reshape(len(self.names), 4, 4)
        # Preallocated work and results.
        self._value = np.zeros(J)
        self._sin = np.zeros(J)
        self._one_minus_cos = np.zeros(J)
        self._spread_values = np.zeros((J, 4, 4))
        self._flat_values = self._spread_values.reshape(-1)
        self._term = np.zeros((J, 4, 4))
        self._identity = np.tile(np.eye(4), (J, 1, 1))
        self._M = np.zeros((J, 4, 4))
        self._AM = np.zeros((J, 4, 4))
        self._joint_world = np.tile(np.eye(4), (J + 1, 1, 1))
        self._gathered = np.zeros((len(self.names), 4, 4))
        self.T_world = np.zeros((len(self.names), 4, 4))
        # Joints of one depth: (their carriers' rows, a gather buffer, their A·M, their
        # rows of the joint poses); a depth's joints only hang under shallower ones.
        self._levels: list[tuple[npt.NDArray[Any], ...]] = []
        start = 0
        while start < J:
            stop = start
            while stop < J and depth[joint_names[stop]] == depth[joint_names[start]]:
                stop += 1
            self._levels.append(
                (
                    self._carrier_of_joint[start:stop],
                    np.zeros((stop - start, 4, 4)),
                    self._AM[start:stop],
                    self._joint_world[start:stop],
                )
            )
            start = stop
        self.update(self.variables.default().vector)

    def index_of(self, name: str) -> int:
        """The row of frame ``name`` in :attr:`T_world` (resolve once, outside loops)."""
        row = self.index.get(name)
        if row is None:
            raise SceneError(f"unknown frame '{name}'", expected=one_of(self.index))
        return row

    def update(self, q: npt.NDArray[np.float64]) -> None:
        """Compute ``T_world`` of every frame for variables ``q`` (in the order of
        ``graph.variables``). Allocates nothing."""
        np.take(q, self._variable, out=self._value, mode="clip")
        np.multiply(self._value, self._multiplier, out=self._value)
        np.add(self._value, self._offset, out=self._value)
        np.sin(self._value, out=self._sin)
        np.cos(self._value, out=self._one_minus_cos)
        np.subtract(1.0, self._one_minus_cos, out=self._one_minus_cos)
        spread, flat, term, M = self._spread_values, self._flat_values, self._term, self._M
        np.take(self._sin, self._spread, out=flat, mode="clip")
        np.multiply(self._K, spread, out=M)
        np.take(self._one_minus_cos, self._spread, out=flat, mode="clip")
        np.multiply(self._K2, spread, out=term)
        np.add(M, term, out=M)
        np.take(self._value, self._spread, out=flat, mode="clip")
        np.multiply(self._P, spread, out=term)
        np.add(M, term, out=M)
        np.add(M, self._identity, out=M)
        np.matmul(self._A, M, out=self._AM)
        joint_world = self._joint_world
        for carriers, gathered, am, rows in self._levels:
            np.take(joint_world, carriers, axis=0, out=gathered, mode="clip")
            np.matmul(gathered, am, out=rows)
        np.take(joint_world, self._frame_carrier, axis=0, out=self._gathered, mode="clip")
        np.matmul(self._gathered, self._C, out=self.T_world)
