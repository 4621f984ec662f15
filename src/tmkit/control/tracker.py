"""The control law of one tick: from the joint reference (and a workspace task) to the
joint command, within position, velocity and acceleration limits.

``Tracker.step(state, dt) -> command`` is a function of its input (a
:class:`TickInput`), the tick's length and the tracker's own command state; it writes
into buffers made at construction and allocates nothing.

Per tick, for the command ``q_c`` (what the joints are told to be at), with the
previous command velocity ``v_prev``:

1. The wanted velocity ``v_des``: ``(q_ref + offset − q_c)/dt`` (follow the
   reference), ``(q_ref − q_ref_prev)/dt`` when the offset is free (follow the
   reference's motion while the workspace term corrects), or 0 when stopping.
2. The box: ``lo ≤ v ≤ hi`` with the position limits reached within the tick and
   with room to brake to rest before them at a_max, the velocity limits, and
   ``|v − v_prev| ≤ a_max·dt`` (given way where it conflicts with the position box).
3. Joints of the tick's arm: the correction QP (:mod:`tmkit.control.qp`) with the
   workspace term when a task is active: the end effector's twist should be
   ``J·v_des + gain·e`` with ``e`` the pose error from the command's pose to the
   corrected plan pose. Other joints: their part of the same objective, solved in
   closed form (``v_des/(1+λ)`` clipped into the box).
4. ``q_c ← q_c + v·dt``; the command is ``q_c`` and, as feedforward, ``v``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from tmkit.control.arm import ArmKinematics
from tmkit.control.errors import ControlError
from tmkit.control.joints import JointSet
from tmkit.control.poses import PoseWork
from tmkit.control.qp import CorrectionQP, QPSettings
from tmkit.control.segment import WorkspaceTask
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TrackerSettings:
    """``workspace_gain`` (1/s): how fast the workspace error closes; weights of the
    workspace rows relative to the joint term: ``position_weight`` per (m/s)²,
    ``orientation_weight`` per (rad/s)²; ``braking``: keep room to stop before the
    position limits."""

    workspace_gain: float = 20.0
    position_weight: float = 100.0
    orientation_weight: float = 10.0
    braking: bool = True
    qp: QPSettings = field(default_factory=QPSettings)

    def __post_init__(self) -> None:
        for name in ("workspace_gain", "position_weight", "orientation_weight"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ControlError(f"{name} must be finite and ≥ 0, got {value}")


class TickInput:
    """What the tracker needs for one tick (written in place by the controller):
    ``q_ref`` and ``v_ref`` the joint reference (rad, rad/s) at the end of the tick,
    ``offset`` the wanted
    ``q_c − q_ref`` (unless ``free_offset``), ``stop`` to decelerate to rest, ``arm``
    whose QP runs, ``task`` the workspace task (or ``None``) and ``blend`` how much of
    its correction applies."""

    def __init__(self, n: int) -> None:
        self.q_ref = np.zeros(n)
        self.v_ref = np.zeros(n)
        self.offset = np.zeros(n)
        self.free_offset = False
        self.stop = False
        self.arm = 0
        self.task: WorkspaceTask | None = None
        self.blend = 0.0


class Command:
    """The tracker's output: ``positions`` (rad or m) and ``velocities`` (feedforward)
    to send, ``desired`` (where the tick aimed before limits: the reference with its
    offset), the workspace ``error`` (6,: m then rad) and its position norm, the QP
    time (s). Overwritten by every tick."""

    def __init__(self, n: int) -> None:
        self.positions = np.zeros(n)
        self.velocities = np.zeros(n)
        self.desired = np.zeros(n)
        self.workspace_error = np.zeros(6)
        self.workspace_error_norm = 0.0
        self.qp_time = 0.0


class _Arm:
    """One end effector: kinematics at the command and at the reference, its QP and
    the buffers of its joints."""

    def __init__(self, graph: SceneGraph, joints: JointSet, tip: str, qp: QPSettings) -> None:
        self.tip = tip
        self.at_command = ArmKinematics(graph, joints, tip)
        self.at_reference = ArmKinematics(graph, joints, tip)
        self.indices = self.at_command.indices
        k = len(self.indices)
        self.qp = CorrectionQP(k, 6, qp)
        self.work = PoseWork()
        self.target = np.eye(4)
        self.v_ref = np.zeros(k)
        self.lo = np.zeros(k)
        self.hi = np.zeros(k)
        self.twist = np.zeros(6)
        self.scratch = np.zeros(6)
        self.previous_target = np.eye(4)
        self.previous_task: object = None  # the task the previous target belongs to
        self.zero_jacobian = np.zeros((6, k))
        self.zero_twist = np.zeros(6)


class Tracker:
    """The control law over ``joints``, with one QP per end effector in
    ``end_effectors`` (frames of ``graph``)."""

    def __init__(
        self,
        joints: JointSet,
        graph: SceneGraph,
        end_effectors: Sequence[str],
        settings: TrackerSettings | None = None,
    ) -> None:
        if not end_effectors:
            raise ControlError("the tracker needs at least one end effector frame")
        self.joints = joints
        self.settings = settings or TrackerSettings()
        self.arms = [_Arm(graph, joints, tip, self.settings.qp) for tip in end_effectors]
        n = len(joints)
        self.command = Command(n)
        self._v_prev = np.zeros(n)
        self._q_ref_prev = np.zeros(n)
        self._v_des = np.zeros(n)
        self._v = np.zeros(n)
        self._lo = np.zeros(n)
        self._hi = np.zeros(n)
        self._room = np.zeros(n)
        self._step = np.zeros(n)
        self._a_dt = np.zeros(n)
        self._residual = np.zeros(n)
        self._brake_step = np.zeros(n)
        self._brake_m = np.zeros(n)
        self._brake_tmp = np.zeros(n)
        self._neg_velocity = -joints.velocity
        self._weights = np.array(
            [self.settings.position_weight] * 3 + [self.settings.orientation_weight] * 3
        )
        self._no_weights = np.zeros(6)
        self._shrink = 1.0 / (1.0 + self.settings.qp.regularization)

    def arm_index(self, tip: str) -> int:
        for i, arm in enumerate(self.arms):
            if arm.tip == tip:
                return i
        raise ControlError(f"no end effector '{tip}'", expected=", ".join(a.tip for a in self.arms))

    def reset(self, q: FloatArray) -> None:
        """Hold at ``q`` (moved into the limits), at rest."""
        np.clip(q, self.joints.lower, self.joints.upper, out=self.command.positions)
        np.copyto(self.command.desired, self.command.positions)
        np.copyto(self._q_ref_prev, self.command.positions)
        self._v_prev.fill(0.0)
        self.command.velocities.fill(0.0)
        self.command.workspace_error.fill(0.0)
        self.command.workspace_error_norm = 0.0

    def step(self, state: TickInput, dt: float) -> Command:
        """One tick of ``dt`` s (see the module docstring); the command, in place."""
        command = self.command
        if not dt > 0.0:
            return command
        joints = self.joints
        q_c, v_des, desired = command.positions, self._v_des, command.desired
        inv_dt = 1.0 / dt
        if state.stop:
            v_des.fill(0.0)
            np.copyto(desired, q_c)
        else:
            # Where the command should be at the end of the tick ...
            if state.free_offset:
                np.subtract(state.q_ref, self._q_ref_prev, out=desired)
                np.add(desired, q_c, out=desired)
            else:
                np.add(state.q_ref, state.offset, out=desired)
            # ... reached by the reference's velocity plus a catch-up that brakes in
            # time to stop on it (no overshoot after a jump of the reference).
            residual, room = self._residual, self._room
            np.multiply(state.v_ref, dt, out=residual)
            np.subtract(desired, residual, out=residual)
            np.subtract(residual, q_c, out=residual)
            np.abs(residual, out=room)
            self._braking_speed(room, dt)
            np.copysign(room, residual, out=room)
            np.add(state.v_ref, room, out=v_des)
        self._box(dt, inv_dt)
        v = self._v
        np.multiply(v_des, self._shrink, out=v)
        np.clip(v, self._lo, self._hi, out=v)
        arm = self.arms[state.arm]
        np.take(v_des, arm.indices, out=arm.v_ref, mode="clip")
        np.take(self._lo, arm.indices, out=arm.lo, mode="clip")
        np.take(self._hi, arm.indices, out=arm.hi, mode="clip")
        task = None if state.stop else state.task
        if task is not None:
            J, twist = self._workspace(arm, task, state.blend, dt)
            weights = self._weights
        else:
            J, twist, weights = arm.zero_jacobian, arm.zero_twist, self._no_weights
            arm.previous_task = None
            command.workspace_error.fill(0.0)
            command.workspace_error_norm = 0.0
        x = arm.qp.solve(J, twist, weights, arm.v_ref, arm.lo, arm.hi)
        np.put(v, arm.indices, x)
        command.qp_time = arm.qp.last_time
        np.multiply(v, dt, out=self._step)
        np.add(q_c, self._step, out=q_c)
        np.clip(q_c, joints.lower, joints.upper, out=q_c)
        np.copyto(self._v_prev, v)
        np.copyto(command.velocities, v)
        np.copyto(self._q_ref_prev, state.q_ref)
        return command

    def _braking_speed(self, distance: FloatArray, dt: float) -> None:
        """``distance`` ← the fastest speed this tick from which braking by A = a_max·dt
        per tick stops within it. Starting at v, the ticks move dt·(v + (v−A) + ...);
        that sum is d_m = dt·A·m(m+1)/2 at v = m·A and linear in between, so
        v = m·A + (d − d_m)/(dt·(m+1)) with m the largest integer where d_m ≤ d."""
        A, m, tmp = self._brake_step, self._brake_m, self._brake_tmp
        np.multiply(self.joints.acceleration, dt, out=A)
        # m = floor((√(1 + 8d/(dt·A)) − 1)/2)
        np.multiply(A, dt, out=tmp)
        np.divide(distance, tmp, out=m)
        np.multiply(m, 8.0, out=m)
        np.add(m, 1.0, out=m)
        np.sqrt(m, out=m)
        np.subtract(m, 1.0, out=m)
        np.multiply(m, 0.5, out=m)
        np.floor(m, out=m)
        # d − d_m, then / (dt·(m+1)), then + m·A
        np.add(m, 1.0, out=tmp)
        np.multiply(tmp, m, out=tmp)
        np.multiply(tmp, A, out=tmp)
        np.multiply(tmp, 0.5 * dt, out=tmp)
        np.subtract(distance, tmp, out=distance)
        np.add(m, 1.0, out=tmp)
        np.multiply(tmp, dt, out=tmp)
        np.divide(distance, tmp, out=distance)
        np.multiply(m, A, out=m)
        np.add(distance, m, out=distance)

    def _box(self, dt: float, inv_dt: float) -> None:
        joints, q_c = self.joints, self.command.positions
        lo, hi, room = self._lo, self._hi, self._room
        np.subtract(joints.lower, q_c, out=lo)
        np.multiply(lo, inv_dt, out=lo)
        np.maximum(lo, self._neg_velocity, out=lo)
        np.subtract(joints.upper, q_c, out=hi)
        np.multiply(hi, inv_dt, out=hi)
        np.minimum(hi, joints.velocity, out=hi)
        if self.settings.braking:
            for upper_side in (True, False):
                if upper_side:
                    np.subtract(joints.upper, q_c, out=room)
                else:
                    np.subtract(q_c, joints.lower, out=room)
                np.maximum(room, 0.0, out=room)
                self._braking_speed(room, dt)
                if upper_side:
                    np.minimum(hi, room, out=hi)
                else:
                    np.negative(room, out=room)
                    np.maximum(lo, room, out=lo)
        np.minimum(lo, hi, out=lo)  # lo ≤ 0 ≤ hi within the limits; a guard all the same
        # Acceleration: |v − v_prev| ≤ a·dt, moved into the position/velocity box.
        a_dt = self._a_dt
        np.multiply(joints.acceleration, dt, out=a_dt)
        np.subtract(self._v_prev, a_dt, out=room)
        np.add(self._v_prev, a_dt, out=a_dt)
        np.clip(a_dt, lo, hi, out=hi)
        np.clip(room, lo, hi, out=lo)

    def _workspace(
        self, arm: _Arm, task: WorkspaceTask, blend: float, dt: float
    ) -> tuple[FloatArray, FloatArray]:
        command = self.command
        arm.at_reference.update(self._q_ref_prev, with_jacobian=False)
        arm.work.corrected_target(
            arm.at_reference.T_world_tip, task.C_left, task.C_right, blend, arm.target
        )
        arm.at_command.update(command.positions)
        error = arm.work.error(arm.target, arm.at_command.T_world_tip, command.workspace_error)
        command.workspace_error_norm = math.sqrt(
            float(error[0]) ** 2 + float(error[1]) ** 2 + float(error[2]) ** 2
        )
        J = arm.at_command.jacobian
        if arm.previous_task is task:
            # Feedforward: the target's own motion since the last tick (the plan's
            # end-effector velocity, the correction's ramp included).
            arm.work.error(arm.target, arm.previous_target, arm.twist)
            np.multiply(arm.twist, 1.0 / dt, out=arm.twist)
        else:
            np.matmul(J, arm.v_ref, out=arm.twist)
        np.copyto(arm.previous_target, arm.target)
        arm.previous_task = task
        np.multiply(error, self.settings.workspace_gain, out=arm.scratch)
        np.add(arm.twist, arm.scratch, out=arm.twist)
        return J, arm.twist
