"""Name tables of a compiled model: where each scene joint, object, frame and grasp weld
lives in MuJoCo's arrays, resolved once so that loops index arrays and never names.

A :class:`JointEntry` links a scene joint (a frame with a joint, named like the URDF
joint) to its MuJoCo joint (``qpos`` / ``dof`` addresses), its servo (``actuator``) and
the configuration variable that drives it: joint value = ``multiplier`` · variable +
``offset`` (mimic joints follow another joint's variable).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.scene.graph import SceneGraph
from tmkit.sim.errors import SimError
from tmkit.sim.layout import ModelLayout
from tmkit.sim.mjcf import weld_name

IndexArray = npt.NDArray[np.intp]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class JointEntry:
    name: str
    variable: str
    variable_index: int
    multiplier: float
    offset: float
    qpos: int
    dof: int
    actuator: int
    lower: float
    upper: float


@dataclass(frozen=True)
class ObjectEntry:
    """A movable object: its body and the addresses of its free joint (7 qpos: position,
    quaternion w x y z; 6 dofs)."""

    name: str
    body: int
    qpos: int
    dof: int


@dataclass(frozen=True, eq=False)
class ModelTables:
    joints: tuple[JointEntry, ...]
    objects: tuple[ObjectEntry, ...]
    bodies: Mapping[str, int]
    sites: Mapping[str, int]
    welds: Mapping[str, int]  # object -> its grasp weld (an equality)
    # The joints' addresses and maps as arrays (in the order of ``joints``).
    qpos: IndexArray
    dof: IndexArray
    actuator: IndexArray
    variable_index: IndexArray
    multiplier: FloatArray
    offset: FloatArray

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)


def _id(model: Any, kind: str, name: str) -> int:
    import mujoco

    index = int(mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name))
    if index < 0:
        raise SimError(f"the compiled model has no {kind} '{name}'")
    return index


def tables_of(model: Any, graph: SceneGraph, layout: ModelLayout) -> ModelTables:
    """The tables of ``model``, compiled from ``layout`` of ``graph``."""
    variables = graph.variables
    joints = []
    for link in layout.links:
        joint = link.joint
        if joint is None:
            continue
        mj_joint = _id(model, "joint", link.name)
        limits = joint.limits
        joints.append(
            JointEntry(
                name=link.name,
                variable=joint.variable,
                variable_index=variables.index_of(joint.variable),
                multiplier=joint.multiplier,
                offset=joint.offset,
                qpos=int(model.jnt_qposadr[mj_joint]),
                dof=int(model.jnt_dofadr[mj_joint]),
                actuator=_id(model, "actuator", link.name),
                lower=limits.lower if limits is not None else -np.inf,
                upper=limits.upper if limits is not None else np.inf,
            )
        )
    objects = []
    for name in layout.objects:
        mj_joint = _id(model, "joint", name)
        objects.append(
            ObjectEntry(
                name,
                _id(model, "body", name),
                int(model.jnt_qposadr[mj_joint]),
                int(model.jnt_dofadr[mj_joint]),
            )
        )
    welds = {obj: _id(model, "equality", weld_name(obj)) for obj in layout.objects}
    return ModelTables(
        joints=tuple(joints),
        objects=tuple(objects),
        bodies=MappingProxyType({b.name: _id(model, "body", b.name) for b in layout.bodies}),
        sites=MappingProxyType({f: _id(model, "site", f) for f in layout.body_of}),
        welds=MappingProxyType(welds),
        qpos=np.array([j.qpos for j in joints], dtype=np.intp),
        dof=np.array([j.dof for j in joints], dtype=np.intp),
        actuator=np.array([j.actuator for j in joints], dtype=np.intp),
        variable_index=np.array([j.variable_index for j in joints], dtype=np.intp),
        multiplier=np.array([j.multiplier for j in joints], dtype=np.float64),
        offset=np.array([j.offset for j in joints], dtype=np.float64),
    )
