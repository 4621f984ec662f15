"""Walking a straight joint-space motion for the independent re-check: each step chosen
by forward kinematics so that no moved frame with collision geometry travels more than
the resolution (m) and no joint more than :data:`MAX_JOINT_STEP` between two collision
checks (see :mod:`tmkit.motion.verify`); and the time at which a rest-to-rest quintic
motion has covered a fraction of its piece.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from tmkit.motion.models import SceneModels

FloatArray = npt.NDArray[np.float64]

#: Largest change (rad or m) of any joint between two checks.
MAX_JOINT_STEP = 0.05


def quintic_time(fraction: float, t0: float, t1: float) -> float:
    """The time at which the rest-to-rest quintic scaling has covered ``fraction``."""
    low, high = 0.0, 1.0
    for _ in range(50):
        tau = (low + high) / 2.0
        if tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau) < fraction:
            low = tau
        else:
            high = tau
    return t0 + (low + high) / 2.0 * (t1 - t0)


class Sweep:
    """Walks the straight pieces of one segment in one graph, counting the collision
    checks made and the largest travel of a moved frame between two of them (m)."""

    def __init__(self, models: SceneModels, variables: tuple[str, ...], resolution: float) -> None:
        import pinocchio as pin

        self.models = models
        self.resolution = resolution
        graph = models.graph
        moved: set[str] = set()
        wanted = set(variables)
        for frame in graph.frames():
            joint = frame.joint
            if frame.parent in moved or (joint is not None and joint.variable in wanted):
                moved.add(frame.name)
        kin = models.kinematics
        bodies = [n for n in graph.order if n in moved and graph[n].collision_geometry]
        self.frame_ids = [kin.frame_id(name) for name in bodies or sorted(moved)]
        self._fk = pin.framesForwardKinematics
        self.checks = 0
        self.largest = 0.0

    def points(self, q: FloatArray) -> FloatArray:
        kin = self.models.kinematics
        self._fk(kin.model, kin.data, kin.q_pin(q))
        placements = kin.data.oMf
        if not self.frame_ids:
            return np.zeros((0, 3))
        return np.array([placements[i].translation for i in self.frame_ids])

    def collides(self, q: FloatArray) -> bool:
        self.checks += 1
        return bool(self.models.checker.in_collision(q))

    def first_collision(self, q_a: FloatArray, q_b: FloatArray) -> tuple[float, FloatArray] | None:
        """The first colliding (fraction, configuration) after ``q_a`` up to ``q_b``."""
        delta = q_b - q_a
        largest_joint = float(np.max(np.abs(delta))) if delta.size else 0.0
        if largest_joint == 0.0:
            return None
        h_max = min(1.0, MAX_JOINT_STEP / largest_joint)
        s, h = 0.0, h_max
        P = self.points(q_a)
        while s < 1.0:
            h = min(h, 1.0 - s)
            while True:
                q = q_a + (s + h) * delta
                P_new = self.points(q)
                travel = float(np.max(np.linalg.norm(P_new - P, axis=1))) if len(P) else 0.0
                if travel <= self.resolution or h < 1e-9:
                    break
                h *= max(0.1, 0.9 * self.resolution / travel)  # travel is about ∝ h
            s = 1.0 if s + h >= 1.0 - 1e-12 else s + h
            self.largest = max(self.largest, travel)
            if self.collides(q_a + s * delta):
                return s, q_a + s * delta
            P = P_new
            # The next step: the one that would move this much, a little less.
            grow = 0.95 * self.resolution / travel if travel > 0.0 else 2.0
            h = min(h * min(2.0, grow), h_max)
        return None
