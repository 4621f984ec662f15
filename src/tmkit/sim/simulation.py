"""A running simulation of a :class:`~tmkit.sim.model.SimModel`: state, servo targets,
stepping, readings and grasps.

A :class:`Simulation` owns a copy of the MuJoCo model (a grasp writes the grasping link
and the relative pose into the object's weld) and one ``MjData``. It is not thread-safe:
one thread steps it (the node's simulation thread) and everything else goes through
that thread.

Servo targets are kept per configuration variable (the scene's variable order, rad or
m), clamped to the variable's limits; every joint's position servo follows its
variable (mimic joints through their multiplier and offset), with an optional velocity
feed-forward: the servo force is ``kp (q_ref − q) + kv (q̇_ref − q̇)``, limited to the
URDF effort. Until commanded the servos hold the start configuration, and gravity
compensation holds the links' weight, so the robot keeps its pose.

Readings go into caller-owned arrays and allocate nothing: joint positions (the
variable's value for a joint named like its variable, the joint's own value for mimic
joints, as in ``/joint_states``), velocities, and efforts (servo force plus the gravity
compensation: the torque the joint's motor exerts, N·m or N); object poses as rows
``x y z qx qy qz qw`` in the root frame.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.scene.transforms import Transform
from tmkit.sim.contact_filter import ReleaseFilter
from tmkit.sim.errors import SimError
from tmkit.sim.mjcf import START_KEY
from tmkit.sim.model import SimModel

FloatArray = npt.NDArray[np.float64]

#: Steps between checks whether released objects are clear of the hand.
RELEASE_CHECK_STEPS = 10


class Simulation:
    """The state of one simulated world (see the module docstring)."""

    def __init__(self, model: SimModel) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = model
        self.m = copy.copy(model.mj_model)
        self.data = mujoco.MjData(self.m)
        # Views of MjData's arrays, taken once (each attribute access makes a new view).
        d = self.data
        self._qpos, self._qvel, self._ctrl = d.qpos, d.qvel, d.ctrl
        self._qfrc_actuator, self._qfrc_gravcomp = d.qfrc_actuator, d.qfrc_gravcomp
        tables = model.tables
        self._tables = tables
        variables = model.graph.variables
        self._lower = np.array(variables.lower)
        self._upper = np.array(variables.upper)
        self._targets = np.array(model.start.vector)
        self._velocities = np.zeros(len(variables))
        gain = self.m.actuator_gainprm[tables.actuator, 0]
        self._feedforward = -self.m.actuator_biasprm[tables.actuator, 2] / gain
        # /joint_states semantics: a joint named like its variable reports the variable.
        own = np.array([j.name == j.variable for j in tables.joints], dtype=bool)
        self._read_offset = np.where(own, tables.offset, 0.0)
        self._read_scale = np.where(own, 1.0 / tables.multiplier, 1.0)
        self._read_as_is = bool(np.all(self._read_offset == 0) and np.all(self._read_scale == 1))
        # qpos of each object's free joint in the order x y z qx qy qz qw (MuJoCo: w first)
        self._object_qpos = np.array(
            [[o.qpos + i for i in (0, 1, 2, 4, 5, 6, 3)] for o in tables.objects], dtype=np.intp
        ).reshape(len(tables.objects), 7)
        self._object_dofs = np.array([o.dof for o in tables.objects], dtype=np.intp)
        self._attached: dict[str, str | None] = dict.fromkeys(tables.object_names)
        self._key = int(mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_KEY, START_KEY))
        self._joint_buffer = np.zeros(len(tables.joints))
        self._ctrl_buffer = np.zeros(len(tables.joints))
        self._kinematics_current = False
        self._release = ReleaseFilter(
            self.m, {o.name: o.body for o in tables.objects}, clearance=0.002
        )
        self.steps = 0
        self.reset()

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Simulated time since the last reset, s."""
        return float(self.data.time)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._tables.joint_names

    @property
    def object_names(self) -> tuple[str, ...]:
        return self._tables.object_names

    def reset(self) -> None:
        """Back to the start: the start configuration held, objects at their (perturbed)
        start poses, at rest, grasped as the scene has them, time 0."""
        mujoco = self._mujoco
        mujoco.mj_resetDataKeyframe(self.m, self.data, self._key)
        self.data.eq_active[:] = False
        self._attached = dict.fromkeys(self._attached)
        self._release.clear()
        self.steps = 0
        self._targets[:] = self.model.start.vector
        self._velocities[:] = 0.0
        self._write_ctrl()
        mujoco.mj_forward(self.m, self.data)
        self._kinematics_current = True
        graph, layout = self.model.graph, self.model.layout
        for name in layout.objects:
            body = layout.grasp_body(graph[name].parent)
            if body is not None:
                self._weld(name, body)

    # ------------------------------------------------------------------ commands
    def targets_of(self, values: Mapping[str, float]) -> FloatArray:
        """The current targets with the named variables set (a new array)."""
        table = self.model.graph.variables
        targets = self._targets.copy()
        for name, value in values.items():
            if name not in table:
                raise SimError(f"unknown variable '{name}'", expected=one_of(table.names))
            targets[table.index[name]] = value
        return targets

    @property
    def targets(self) -> FloatArray:
        """The servo targets per variable (a read-only view)."""
        view = self._targets.view()
        view.flags.writeable = False
        return view

    def set_targets(self, positions: FloatArray, velocities: FloatArray | None = None) -> None:
        """Servo targets per variable (rad or m; clamped to the limits) and, optionally,
        velocities (rad/s or m/s) fed forward. Copies; allocates nothing."""
        np.clip(positions, self._lower, self._upper, out=self._targets)
        if velocities is None:
            self._velocities[:] = 0.0
        else:
            np.copyto(self._velocities, velocities)
        self._write_ctrl()

    def _write_ctrl(self) -> None:
        t = self._tables
        buffer = self._joint_buffer
        np.take(self._velocities, t.variable_index, out=buffer)
        buffer *= self._feedforward
        np.take(self._targets, t.variable_index, out=self._ctrl_buffer)
        buffer += self._ctrl_buffer
        buffer *= t.multiplier
        buffer += t.offset
        self._ctrl[t.actuator] = buffer

    # ------------------------------------------------------------------ stepping
    def step(self, steps: int = 1) -> None:
        """Advance ``steps`` physics steps (each ``model.timestep`` s)."""
        mj_step, m, d, release = self._mujoco.mj_step, self.m, self.data, self._release
        for _ in range(steps):
            mj_step(m, d)
            self.steps += 1
            if release.active and self.steps % RELEASE_CHECK_STEPS == 0:
                release.update(d)
        self._kinematics_current = False

    # ------------------------------------------------------------------ readings
    def read_joints(
        self, positions: FloatArray, velocities: FloatArray, efforts: FloatArray
    ) -> None:
        """Joint positions, velocities and efforts in ``joint_names`` order, into the
        given arrays (see the module docstring for their meaning)."""
        t = self._tables
        self._qpos.take(t.qpos, out=positions)
        self._qvel.take(t.dof, out=velocities)
        if not self._read_as_is:  # joints with an offset or a scale (URDF ones have none)
            positions -= self._read_offset
            positions *= self._read_scale
            velocities *= self._read_scale
        self._qfrc_actuator.take(t.dof, out=efforts)
        self._qfrc_gravcomp.take(t.dof, out=self._joint_buffer)
        efforts += self._joint_buffer

    def read_objects(self, poses: FloatArray) -> None:
        """Object poses (rows x y z qx qy qz qw, root frame) in ``object_names`` order."""
        self._qpos.take(self._object_qpos, out=poses)

    def object_velocity(self, name: str) -> FloatArray:
        """Linear and angular velocity of an object (6,), m/s and rad/s (a new array)."""
        index = self._object_index(name)
        dof = self._object_dofs[index]
        return np.array(self.data.qvel[dof : dof + 6])

    def frame_pose(self, name: str) -> Transform:
        """``T_root_frame`` of any scene frame, now (a new 4×4 array)."""
        site = self._tables.sites.get(name)
        if site is None:
            raise SimError(f"unknown frame '{name}'", expected=one_of(self._tables.sites))
        self._update_kinematics()
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[site]
        return T

    def _update_kinematics(self) -> None:
        if not self._kinematics_current:
            self._mujoco.mj_kinematics(self.m, self.data)
            self._kinematics_current = True

    # ------------------------------------------------------------------ grasps
    def attached(self, name: str) -> str | None:
        """The robot link object ``name`` is welded to, or ``None``."""
        self._object_index(name)
        return self._attached[name]

    def grasp(self, name: str, frame: str) -> str:
        """Weld object ``name`` to the robot link carrying ``frame`` at their current
        relative pose (releasing any other weld of it); the link's name."""
        self._object_index(name)
        layout = self.model.layout
        if frame not in layout.body_of:
            raise SimError(f"unknown frame '{frame}'", expected=one_of(layout.body_of))
        body = layout.grasp_body(frame)
        if body is None:
            raise SimError(
                f"frame '{frame}' is not on the robot's moving links, so '{name}' cannot "
                "be grasped by it",
                expected=one_of(f for f in layout.body_of if layout.grasp_body(f)),
            )
        self._weld(name, body)
        return body

    def follow_parent(self, name: str, parent: str) -> str | None:
        """Make object ``name``'s grasp match a new scene parent: welded to the robot
        link carrying ``parent`` when ``parent`` is on the robot's moving links,
        released otherwise (the root, a static frame, another object). What changed, in
        words, or ``None`` when nothing did."""
        self._object_index(name)
        layout = self.model.layout
        if parent != layout.root and parent not in layout.body_of:
            raise SimError(
                f"unknown parent frame '{parent}' for '{name}'",
                expected=one_of([layout.root, *layout.body_of]),
            )
        body = layout.grasp_body(parent) if parent != layout.root else None
        if body == self._attached[name]:
            return None
        if body is None:
            self.release(name)
            return f"released {name} (now under {parent})"
        self._weld(name, body)
        return f"grasped {name} with {body} (now under {parent})"

    def release(self, name: str) -> bool:
        """Switch off the weld of object ``name``; whether it was welded. Its contacts
        with the hand that held it stay off until the hand is clear of it
        (:mod:`tmkit.sim.contact_filter`)."""
        link = self._unweld(name)
        if link is None:
            return False
        self._release.release(name, self._tables.bodies[link])
        return True

    def separating(self) -> tuple[str, ...]:
        """Released objects whose contacts with the hand are still off."""
        return tuple(self._release.separating)

    def _unweld(self, name: str) -> str | None:
        self._object_index(name)
        link = self._attached[name]
        if link is not None:
            self.data.eq_active[self._tables.welds[name]] = False
            self._attached[name] = None
        return link

    def _weld(self, name: str, body: str) -> None:
        mujoco = self._mujoco
        self._unweld(name)
        self._release.restore(name)
        self._update_kinematics()
        eq = self._tables.welds[name]
        b1, b2 = self._tables.bodies[body], self._tables.bodies[name]
        self.m.eq_obj1id[eq] = b1  # the object's one weld, to the grasping link
        d = self.data
        R1 = d.xmat[b1].reshape(3, 3)
        relpose = self.m.eq_data[eq]
        relpose[0:3] = 0.0  # anchor: the object's origin
        relpose[3:6] = R1.T @ (d.xpos[b2] - d.xpos[b1])
        q1_inverse = np.zeros(4)
        mujoco.mju_negQuat(q1_inverse, d.xquat[b1])
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, q1_inverse, d.xquat[b2])
        relpose[6:10] = q
        relpose[10] = 1.0  # torque scale
        d.eq_active[eq] = True
        self._attached[name] = body

    def _object_index(self, name: str) -> int:
        try:
            return self._tables.object_names.index(name)
        except ValueError:
            raise SimError(
                f"'{name}' is not a movable object of the simulation",
                expected=one_of(self._tables.object_names),
            ) from None
