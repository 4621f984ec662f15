"""Kinematics of a scene graph through Pinocchio: forward kinematics, frame Jacobians,
and reduced models of the chain of frames between a root and a tip.

:class:`KinematicModel` builds one Pinocchio model of a whole graph: one Pinocchio
joint per moving frame (named like the frame), one Pinocchio frame per scene frame
(fixed frames are placed on the joint that carries them), and the links' inertia.
Joints that share a variable (mimics) stay separate Pinocchio joints; a linear map
``q_pin = multiplier * q[variable] + offset`` turns a configuration vector (in the
order of ``graph.variables``) into Pinocchio's, and Jacobians are taken with respect
to the variables.

Jacobians are 6 × n: rows 0–2 the linear velocity of the frame's origin, rows 3–5 the
angular velocity, both in world coordinates (Pinocchio's ``LOCAL_WORLD_ALIGNED``).

A model and its chains hold a Pinocchio ``Data`` each: use one per thread
(:meth:`KinematicModel.copy`, :meth:`Chain.copy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.scene.config import Configuration, VariableTable
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame, Joint, JointKind
from tmkit.scene.graph import SceneGraph
from tmkit.scene.transforms import Transform

if TYPE_CHECKING:
    from tmkit.scene.chain import Chain

Vector = npt.NDArray[np.float64]


def _joint_model(joint: Joint) -> object:
    import pinocchio as pin

    axis = np.asarray(joint.axis, dtype=np.float64)
    aligned = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}
    letter = aligned.get((float(axis[0]), float(axis[1]), float(axis[2])))
    if joint.kind == JointKind.REVOLUTE:
        if letter is not None:
            return getattr(pin, f"JointModelR{letter}")()
        return pin.JointModelRevoluteUnaligned(axis)
    if letter is not None:
        return getattr(pin, f"JointModelP{letter}")()
    return pin.JointModelPrismaticUnaligned(axis)


def _inertia(frame: Frame, T_joint_frame: Transform) -> tuple[object, object] | None:
    import pinocchio as pin

    inertial = frame.inertial
    if inertial is None or inertial.mass <= 0.0:
        return None
    xx, xy, xz, yy, yz, zz = inertial.inertia
    I_com = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    R = inertial.T_frame_inertial[:3, :3]
    lever = inertial.T_frame_inertial[:3, 3]
    return pin.Inertia(inertial.mass, lever, R @ I_com @ R.T), pin.SE3(T_joint_frame)


class KinematicModel:
    """A Pinocchio model of ``graph`` (see the module docstring)."""

    def __init__(self, graph: SceneGraph) -> None:
        import pinocchio as pin

        self.graph = graph
        self.variables: VariableTable = graph.variables
        model = pin.Model()
        model.name = "scene"
        carrier: dict[str, tuple[int, Transform]] = {graph.root: (0, np.eye(4))}
        frame_ids: dict[str, int] = {graph.root: 0}
        q_variable: list[int] = []
        q_multiplier: list[float] = []
        q_offset: list[float] = []
        for frame in graph.frames():
            parent_joint, T_joint_parent = carrier[frame.parent]
            T_joint_frame = T_joint_parent @ frame.T_parent_frame
            joint = frame.joint
            if joint is not None:
                joint_id = model.addJoint(
                    parent_joint, _joint_model(joint), pin.SE3(T_joint_frame), frame.name
                )
                carrier[frame.name] = (joint_id, np.eye(4))
                frame_ids[frame.name] = model.addFrame(
                    pin.Frame(frame.name, joint_id, pin.SE3.Identity(), pin.FrameType.JOINT),
                    False,
                )
                q_variable.append(self.variables.index_of(joint.variable))
                q_multiplier.append(joint.multiplier)
                q_offset.append(joint.offset)
                placed = _inertia(frame, np.eye(4))
                if placed is not None:
                    model.appendBodyToJoint(joint_id, *placed)
            else:
                carrier[frame.name] = (parent_joint, T_joint_frame)
                frame_ids[frame.name] = model.addFrame(
                    pin.Frame(
                        frame.name, parent_joint, pin.SE3(T_joint_frame), pin.FrameType.OP_FRAME
                    ),
                    False,
                )
                placed = _inertia(frame, T_joint_frame)
                if placed is not None:
                    model.appendBodyToJoint(parent_joint, *placed)
        self.model = model
        self.data = model.createData()
        self.frame_ids = frame_ids
        self.joint_of = {name: joint for name, (joint, _) in carrier.items()}
        self.T_joint_frame = {name: T for name, (_, T) in carrier.items()}
        # q_pin[j] = multiplier[j] * q[variable[j]] + offset[j]   (Pinocchio joints j)
        self._q_variable = np.array(q_variable, dtype=np.intp)
        self._q_multiplier = np.array(q_multiplier, dtype=np.float64)
        self._q_offset = np.array(q_offset, dtype=np.float64)
        self._q_pin = np.zeros(model.nq)
        self._identity_map = bool(
            np.array_equal(self._q_variable, np.arange(len(self.variables)))
            and np.all(self._q_multiplier == 1.0)
            and np.all(self._q_offset == 0.0)
        )
        # d q_pin / d q: Jacobians with respect to the variables, and the map itself.
        self.dq_pin_dq = np.zeros((model.nv, len(self.variables)))
        self.dq_pin_dq[np.arange(model.nv), self._q_variable] = self._q_multiplier
        self._has_offsets = bool(np.any(self._q_offset != 0.0))

    def copy(self) -> KinematicModel:
        """The same model with its own Pinocchio data (for another thread)."""
        other = object.__new__(KinematicModel)
        other.__dict__.update(self.__dict__)
        other.data = self.model.createData()
        other._q_pin = np.zeros(self.model.nq)
        return other

    def frame_id(self, name: str) -> int:
        """The Pinocchio frame id of scene frame ``name`` (the root is frame 0)."""
        fid = self.frame_ids.get(name)
        if fid is None:
            raise SceneError(f"unknown frame '{name}'", expected=one_of(self.frame_ids))
        return fid

    def q_pin(self, q: npt.ArrayLike | Configuration) -> Vector:
        """Pinocchio's configuration for variables ``q`` (finite values; the result is a
        buffer reused by the next call)."""
        vector = q.vector if isinstance(q, Configuration) else np.asarray(q, dtype=np.float64)
        if self._identity_map:
            return vector
        # One product with the (one entry per row) map: faster than take-scale-shift.
        np.matmul(self.dq_pin_dq, vector, out=self._q_pin)
        if self._has_offsets:
            np.add(self._q_pin, self._q_offset, out=self._q_pin)
        return self._q_pin

    def T_world(self, name: str, q: npt.ArrayLike | Configuration) -> Transform:
        """``T_world_frame`` at ``q`` (a new 4×4)."""
        import pinocchio as pin

        fid = self.frame_id(name)
        pin.forwardKinematics(self.model, self.data, self.q_pin(q))
        return np.array(pin.updateFramePlacement(self.model, self.data, fid).homogeneous)

    def transforms(self, q: npt.ArrayLike | Configuration) -> dict[str, Transform]:
        """``T_world_frame`` of every frame at ``q``."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, self.q_pin(q))
        placements = self.data.oMf
        return {name: np.array(placements[fid].homogeneous) for name, fid in self.frame_ids.items()}

    def jacobian(self, name: str, q: npt.ArrayLike | Configuration) -> npt.NDArray[np.float64]:
        """The 6 × n Jacobian of frame ``name`` with respect to all variables at ``q``."""
        import pinocchio as pin

        fid = self.frame_id(name)
        J = pin.computeFrameJacobian(
            self.model, self.data, self.q_pin(q), fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.asarray(np.reshape(J, (6, -1)) @ self.dq_pin_dq)

    def chain(self, root: str, tip: str, q: Configuration | None = None) -> Chain:
        """The reduced model of the chain from ``root`` to ``tip``: its variables move,
        every other joint is locked at ``q`` (default: the default configuration)."""
        from tmkit.scene.chain import Chain

        return Chain(self, root, tip, q if q is not None else self.variables.default())
