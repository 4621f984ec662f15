"""Forward kinematics and the Jacobian of one frame (an end effector), computed into
preallocated arrays: what the correction QP needs each tick, with nothing allocated.

:class:`ArmKinematics` is built once from the scene graph and the controller's
:class:`~tmkit.control.joints.JointSet`: the chain of frames from the global root to
the tip is reduced to its moving joints, each with the constant transform from the
previous joint (fixed frames folded in; joints whose variable the controller does not
drive are locked at their default value). :meth:`ArmKinematics.update` then writes

- ``T_world_tip`` (4×4): the tip's pose,
- ``jacobian`` (6×k): rows 0–2 the linear velocity of the tip's origin, rows 3–5 its
  angular velocity, both in world axes, per unit velocity of each of the ``k``
  controlled variables that move the tip (``indices`` into the joint set; a mimic
  joint adds its multiplier times its column to its variable's).

The object is not thread-safe: one per thread. Units: m, rad.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from tmkit.control.errors import ControlError
from tmkit.control.joints import JointSet
from tmkit.errors import one_of
from tmkit.scene.frame import JointKind
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]


def _skew(axis: tuple[float, float, float]) -> FloatArray:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class ArmKinematics:
    """Pose and Jacobian of frame ``tip`` of ``graph`` (see the module docstring)."""

    def __init__(self, graph: SceneGraph, joints: JointSet, tip: str) -> None:
        if tip not in graph:
            raise ControlError(f"unknown frame '{tip}'", expected=one_of(graph.names()))
        self.tip = tip
        default = graph.variables.default()
        constant = np.eye(4)  # transform accumulated since the last moving joint
        before: list[FloatArray] = []  # per moving joint: previous joint -> joint at zero
        axes: list[tuple[float, float, float]] = []
        kinds, variables, multipliers, offsets = [], [], [], []
        for name in graph.chain(graph.root, tip):
            frame = graph[name]
            joint = frame.joint
            if joint is None or joint.variable not in joints:
                # Fixed, or not driven by this controller: locked where the scene puts it.
                constant = constant @ graph.local_transform(name, default)
                continue
            before.append(constant @ frame.T_parent_frame)
            constant = np.eye(4)
            axes.append((float(joint.axis[0]), float(joint.axis[1]), float(joint.axis[2])))
            kinds.append(joint.kind)
            variables.append(joints.index_of(joint.variable))
            multipliers.append(joint.multiplier)
            offsets.append(joint.offset)
        if not before:
            raise ControlError(
                f"no joint the controller drives moves frame '{tip}'",
                expected="a tip below at least one controlled joint",
            )
        k = len(before)
        distinct = list(dict.fromkeys(variables))
        #: Indices (into the joint set) of the variables that move the tip, in chain order.
        self.indices = np.array(distinct, dtype=np.intp)
        self._value_of = np.array(variables, dtype=np.intp)  # joint -> joint-set index
        self._multiplier = np.array(multipliers)
        self._offset = np.array(offsets)
        self._A = np.array(before)  # (k, 4, 4)
        self._C = constant  # last joint -> tip
        revolute = np.array([kind == JointKind.REVOLUTE for kind in kinds])
        self._K = np.zeros((k, 4, 4))
        self._K2 = np.zeros((k, 4, 4))
        self._P = np.zeros((k, 4, 4))
        for i, (axis, kind) in enumerate(zip(axes, kinds, strict=True)):
            if kind == JointKind.REVOLUTE:
                s = _skew(axis)
                self._K[i, :3, :3], self._K2[i, :3, :3] = s, s @ s
            else:
                self._P[i, :3, 3] = axis
        self._axes = np.array(axes).reshape(k, 3, 1)
        self._revolute = revolute.astype(np.float64).reshape(k, 1)
        self._prismatic = 1.0 - self._revolute
        # Joint columns -> variable columns: J_var = J_joint @ S (S is k × len(distinct)).
        self._S = np.zeros((k, len(distinct)))
        for i, v in enumerate(variables):
            self._S[i, distinct.index(v)] += multipliers[i]
        # Preallocated work.
        self._value = np.zeros(k)
        self._sin = np.zeros((k, 1, 1))
        self._omc = np.zeros((k, 1, 1))
        self._lin = np.zeros((k, 1, 1))
        self._M = np.zeros((k, 4, 4))
        self._term = np.zeros((k, 4, 4))
        self._identity = np.tile(np.eye(4), (k, 1, 1))
        self._AM = np.zeros((k, 4, 4))
        self._W = np.zeros((k, 4, 4))  # T_world_joint of each moving joint
        self._z = np.zeros((k, 3, 1))  # joint axes in world coordinates
        self._r = np.zeros((k, 3))  # tip origin - joint origin
        self._joint_jacobian = np.zeros((6, k))
        self.T_world_tip = np.eye(4)
        self.jacobian = np.zeros((6, len(distinct)))
        # Views made once: slicing in update() would create view objects per call.
        self._sin_flat = self._sin.reshape(k)
        self._omc_flat = self._omc.reshape(k)
        self._lin_flat = self._lin.reshape(k)
        self._W_rotation = self._W[:, :3, :3]
        self._W_origin = self._W[:, :3, 3]
        self._tip_origin = self.T_world_tip[:3, 3]
        self._z_flat = self._z.reshape(k, 3)
        self._linear_rows = self._joint_jacobian[:3]
        self._angular_rows = self._joint_jacobian[3:]
        self._z_rows = self._z_flat.T  # (3, k) view
        self._revolute_row = self._revolute.reshape(k)
        self._prismatic_row = self._prismatic.reshape(k)
        self._W_list = [self._W[i] for i in range(k)]
        self._AM_list = [self._AM[i] for i in range(k)]
        # The cross product z × r as one contraction with the Levi-Civita symbol.
        self._epsilon = np.zeros((3, 3, 3))
        for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            self._epsilon[a, b, c], self._epsilon[a, c, b] = 1.0, -1.0
        self._identity_map = bool(np.all(self._multiplier == 1.0) and not np.any(self._offset))
        self._all_revolute = bool(np.all(revolute))

    def __len__(self) -> int:
        """How many controlled variables move the tip."""
        return len(self.indices)

    def update(self, q: FloatArray, with_jacobian: bool = True) -> None:
        """Pose (and Jacobian) of the tip for joint-set positions ``q``; allocates nothing."""
        value = self._value
        np.take(q, self._value_of, out=value, mode="clip")
        if not self._identity_map:
            np.multiply(value, self._multiplier, out=value)
            np.add(value, self._offset, out=value)
        np.sin(value, out=self._sin_flat)
        np.cos(value, out=self._omc_flat)
        np.subtract(1.0, self._omc_flat, out=self._omc_flat)
        M, term = self._M, self._term
        np.multiply(self._K, self._sin, out=M)
        np.multiply(self._K2, self._omc, out=term)
        np.add(M, term, out=M)
        if not self._all_revolute:
            np.copyto(self._lin_flat, value)
            np.multiply(self._P, self._lin, out=term)
            np.add(M, term, out=M)
        np.add(M, self._identity, out=M)
        np.matmul(self._A, M, out=self._AM)
        W, AM = self._W_list, self._AM_list
        np.copyto(W[0], AM[0])
        for i in range(1, len(W)):
            np.matmul(W[i - 1], AM[i], out=W[i])
        np.matmul(W[-1], self._C, out=self.T_world_tip)
        if with_jacobian:
            self._update_jacobian()

    def _update_jacobian(self) -> None:
        np.matmul(self._W_rotation, self._axes, out=self._z)
        np.subtract(self._tip_origin, self._W_origin, out=self._r)
        linear, angular, z = self._linear_rows, self._angular_rows, self._z_rows
        np.einsum("mab,ja,jb->mj", self._epsilon, self._z_flat, self._r, out=linear)
        if self._all_revolute:
            np.copyto(angular, z)
        else:
            # Revolute: linear z × r, angular z. Prismatic: linear z, angular 0.
            np.multiply(linear, self._revolute_row, out=linear)
            np.multiply(z, self._prismatic_row, out=angular)  # angular rows as scratch
            np.add(linear, angular, out=linear)
            np.multiply(z, self._revolute_row, out=angular)
        np.matmul(self._joint_jacobian, self._S, out=self.jacobian)
