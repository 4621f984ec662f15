"""The chain of frames to move between a root and a tip: its variables, their bounds,
and fast forward kinematics and Jacobians on a reduced Pinocchio model.

A motion planner plans in the chain's variables (``Chain.variables``, in order from the
root to the tip); the rest of the scene stays at the configuration the chain was made
for. ``Chain.indices`` place chain values into a full configuration vector (for
collision checks of the whole scene).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from tmkit.scene.config import Configuration
from tmkit.scene.errors import SceneError
from tmkit.scene.kinematics import KinematicModel
from tmkit.scene.transforms import Transform, inverse

Vector = npt.NDArray[np.float64]


class Chain:
    """A reduced model of the frames from ``root`` (exclusive) to ``tip``."""

    def __init__(self, kinematics: KinematicModel, root: str, tip: str, q: Configuration) -> None:
        import pinocchio as pin

        graph = kinematics.graph
        self.root, self.tip = root, tip
        self.frames = graph.chain(root, tip)
        joints = [name for name in self.frames if graph[name].joint is not None]
        if not joints:
            raise SceneError(
                f"the chain from '{root}' to '{tip}' has no joints: nothing can move it",
                expected="a root above at least one revolute or prismatic joint",
            )
        names: list[str] = []
        for name in joints:
            joint = graph[name].joint
            if joint is not None and joint.variable not in names:
                names.append(joint.variable)
        self.variables: tuple[str, ...] = tuple(names)
        self.indices = kinematics.variables.indices(names)
        self.lower = kinematics.variables.lower[self.indices].copy()
        self.upper = kinematics.variables.upper[self.indices].copy()
        self.base = q
        model = kinematics.model
        keep = {model.getJointId(name) for name in joints}
        locked = [j for j in range(1, model.njoints) if j not in keep]
        self.model = pin.buildReducedModel(model, locked, kinematics.q_pin(q).copy())
        self.data = self.model.createData()
        self.tip_id = self.model.getFrameId(tip)
        root_T = kinematics.T_world(root, q) if root != graph.root else np.eye(4)
        self.T_world_root: Transform = root_T
        self.T_root_world: Transform = inverse(root_T)
        # Reduced-model joints (in its order) -> chain variables: q_r = m * q[v] + o.
        order = [self.model.names[j] for j in range(1, self.model.njoints)]
        variable_of = {n: graph[n].joint for n in joints}
        self._q_variable = np.array(
            [names.index(variable_of[n].variable) for n in order],  # type: ignore[union-attr]
            dtype=np.intp,
        )
        self._q_multiplier = np.array([variable_of[n].multiplier for n in order])  # type: ignore[union-attr]
        self._q_offset = np.array([variable_of[n].offset for n in order])  # type: ignore[union-attr]
        self._identity_map = bool(
            np.array_equal(self._q_variable, np.arange(len(names)))
            and np.all(self._q_multiplier == 1.0)
            and np.all(self._q_offset == 0.0)
        )
        self._q_reduced = np.zeros(self.model.nq)
        self.dq_reduced_dq = np.zeros((self.model.nv, len(names)))
        self.dq_reduced_dq[np.arange(self.model.nv), self._q_variable] = self._q_multiplier
        self._world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._fk = pin.forwardKinematics
        self._place = pin.updateFramePlacement
        self._jacobian = pin.computeFrameJacobian

    def __len__(self) -> int:
        return len(self.variables)

    def copy(self) -> Chain:
        """The same chain with its own Pinocchio data (for another thread)."""
        other = object.__new__(Chain)
        other.__dict__.update(self.__dict__)
        other.data = self.model.createData()
        other._q_reduced = np.zeros(self.model.nq)
        return other

    def reduced_q(self, q: npt.ArrayLike) -> Vector:
        """The reduced model's configuration for chain values ``q``."""
        vector = np.asarray(q, dtype=np.float64)
        if self._identity_map:
            return vector
        np.matmul(self.dq_reduced_dq, vector, out=self._q_reduced)
        np.add(self._q_reduced, self._q_offset, out=self._q_reduced)
        return self._q_reduced

    def fk(self, q: npt.ArrayLike) -> Transform:
        """``T_world_tip`` for chain values ``q`` (a new 4×4)."""
        self._fk(self.model, self.data, self.reduced_q(q))
        return self._place(self.model, self.data, self.tip_id).homogeneous

    def fk_se3(self, q: npt.ArrayLike) -> object:
        """``T_world_tip`` as a Pinocchio ``SE3`` (a reference into this chain's data:
        copy it to keep it past the next call). The fastest form."""
        self._fk(self.model, self.data, self.reduced_q(q))
        return self._place(self.model, self.data, self.tip_id)

    def T_root_tip(self, q: npt.ArrayLike) -> Transform:
        """``T_root_tip`` for chain values ``q``."""
        return self.T_root_world @ self.fk(q)

    def jacobian(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The 6 × k Jacobian of the tip with respect to the chain variables (world axes)."""
        J = self._jacobian(self.model, self.data, self.reduced_q(q), self.tip_id, self._world)
        if J.ndim == 1:  # eigenpy returns a 6 × 1 matrix as a vector
            J = J.reshape(6, 1)
        return J if self._identity_map else np.asarray(J @ self.dq_reduced_dq)

    def full_vector(self, q: npt.ArrayLike, base: Configuration | None = None) -> Vector:
        """The full configuration vector: ``base`` (default: the chain's) with the chain
        variables set to ``q``."""
        vector = (base or self.base).vector.copy()
        vector[self.indices] = q
        return vector

    def within_bounds(self, q: npt.ArrayLike) -> bool:
        values = np.asarray(q, dtype=np.float64)
        return bool(np.all(values >= self.lower) and np.all(values <= self.upper))
