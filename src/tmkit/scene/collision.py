"""Collision checking of a whole scene for a configuration (coal, through Pinocchio).

Every collision geometry of the graph becomes a coal object placed on the Pinocchio
joint that carries its frame, so an object reparented under a gripper moves with the
gripper. A pair of geometries is checked when their frames are not an allowed pair
and are carried by different joints (parts of one rigid body never move relative to
each other: a table and the blocks resting on it are one body until a block is
grasped). The fast check runs a DynamicAABBTree broadphase and stops at the first
contact; :meth:`CollisionChecker.colliding_pairs` checks every pair and names them.

Contact within ``tolerance`` (m) is not a collision: an object resting exactly on a
table touches it without penetrating (coal's negative security margin; coal has none
for meshes, so pairs with a mesh count any contact).

Building a checker for a graph derived from another (after a reparent) reuses the coal
geometry — BVH trees of meshes included — of every unchanged geometry.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from tmkit.scene.config import Configuration
from tmkit.scene.geometry import Box, Cone, Cylinder, Geometry, Grid, Mesh, Shape, Sphere
from tmkit.scene.graph import SceneGraph
from tmkit.scene.kinematics import KinematicModel

DEFAULT_TOLERANCE = 1e-4
CONE_SEGMENTS = 24


def coal_geometry(shape: Shape) -> object:
    """The coal collision geometry of ``shape`` (meshes as OBBRSS bounding-volume trees)."""
    import coal

    if isinstance(shape, Box):
        return coal.Box(*shape.dimension)
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius)
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius, shape.height)
    if isinstance(shape, Grid):
        return coal.Box(shape.dimension[0], shape.dimension[1], shape.thickness)
    if isinstance(shape, Cone):
        angles = np.linspace(0.0, 2.0 * math.pi, CONE_SEGMENTS, endpoint=False)
        rings = []
        for z, radius in ((0.0, shape.start_radius), (shape.height, shape.end_radius)):
            if radius > 0.0:
                ring = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
                rings.append(np.column_stack([ring, np.full(len(angles), z)]))
            else:
                rings.append(np.array([[0.0, 0.0, z]]))
        points = coal.StdVec_Vec3s()
        points.extend(np.vstack(rings).astype(np.float64))
        return coal.Convex.convexHull(points, False, "")
    mesh: Mesh = shape
    data = mesh.data
    if data is None:
        from pathlib import Path

        from tmkit.scene.meshes import load_mesh

        data = load_mesh(Path(mesh.path))
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(data.triangles), len(data.vertices))
    vertices = np.asarray(data.vertices, dtype=np.float64) * np.asarray(mesh.scale)
    bvh.addVertices(np.ascontiguousarray(vertices))
    bvh.addTriangles(np.ascontiguousarray(data.triangles, dtype=np.int64))
    bvh.endModel()
    return bvh


class CollisionChecker:
    """Collision checks of one scene graph (see the module docstring). One per thread."""

    def __init__(
        self,
        graph: SceneGraph,
        kinematics: KinematicModel | None = None,
        *,
        previous: CollisionChecker | None = None,
        tolerance: float = DEFAULT_TOLERANCE,
    ) -> None:
        import pinocchio as pin

        self.graph = graph
        self.kinematics = kinematics if kinematics is not None else KinematicModel(graph)
        self.tolerance = tolerance
        kin = self.kinematics
        reuse = previous._coal if previous is not None else {}
        self._coal: dict[int, tuple[Geometry, object]] = {}
        model = pin.GeometryModel()
        owners: list[str] = []
        joints: list[int] = []
        meshes: list[bool] = []
        for frame in graph.frames():
            for index, geometry in enumerate(frame.geometry):
                if not geometry.collision:
                    continue
                cached = reuse.get(id(geometry))
                shape = cached[1] if cached is not None else coal_geometry(geometry.shape)
                self._coal[id(geometry)] = (geometry, shape)
                placement = pin.SE3(kin.T_joint_frame[frame.name] @ geometry.T_frame_geometry)
                model.addGeometryObject(
                    pin.GeometryObject(
                        f"{frame.name}/{index}",
                        kin.joint_of[frame.name],
                        kin.frame_ids[frame.name],
                        placement,
                        shape,
                    )
                )
                owners.append(frame.name)
                joints.append(kin.joint_of[frame.name])
                meshes.append(isinstance(geometry.shape, Mesh))
        self.owners: tuple[str, ...] = tuple(owners)
        count = len(owners)
        carried = np.array(joints, dtype=np.intp)
        active = carried[:, None] != carried[None, :]
        if graph.allowed_collisions and count:
            position = {name: i for i, name in enumerate(dict.fromkeys(owners))}
            owner_index = np.array([position[o] for o in owners], dtype=np.intp)
            allowed = np.zeros((len(position), len(position)), dtype=bool)
            for a, b in graph.allowed_collisions:
                if a in position and b in position:
                    allowed[position[a], position[b]] = allowed[position[b], position[a]] = True
            active &= ~allowed[owner_index[:, None], owner_index[None, :]]
        if count:
            model.setCollisionPairs(np.triu(active, 1), True)
        self.model = model
        self.data = pin.GeometryData(model)
        if count:  # coal takes no negative margin for meshes: they get none
            is_mesh = np.array(meshes, dtype=bool)
            margins = np.where(is_mesh[:, None] | is_mesh[None, :], 0.0, -tolerance)
            self.data.setSecurityMargins(model, margins, True, True)
        self.pairs: tuple[tuple[int, int], ...] = tuple(
            (int(p.first), int(p.second)) for p in model.collisionPairs
        )
        self._broadphase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(
            kin.model, model, self.data
        )
        self._first_contact = pin.CollisionCallBackDefault(model, self.data, True)
        self._compute = pin.computeCollisions

    def copy(self) -> CollisionChecker:
        """A checker of the same graph with its own data (for another thread)."""
        return CollisionChecker(
            self.graph, self.kinematics.copy(), previous=self, tolerance=self.tolerance
        )

    def for_graph(self, graph: SceneGraph) -> CollisionChecker:
        """A checker of ``graph`` (e.g. after a reparent) that reuses the coal geometry
        of every geometry the graphs share."""
        return CollisionChecker(graph, previous=self, tolerance=self.tolerance)

    @property
    def pair_count(self) -> int:
        """How many geometry pairs are checked."""
        return len(self.pairs)

    def in_collision(self, q: npt.ArrayLike | Configuration) -> bool:
        """Whether any checked pair is in contact at ``q`` (variables of the graph).
        The fast path: broadphase, first contact ends the search."""
        kin = self.kinematics
        return bool(
            self._compute(kin.model, kin.data, self._broadphase, self._first_contact, kin.q_pin(q))
        )

    def colliding_pairs(self, q: npt.ArrayLike | Configuration) -> tuple[tuple[str, str], ...]:
        """Every pair of frames in contact at ``q`` (each as (a, b) with a < b, sorted)."""
        import pinocchio as pin

        kin = self.kinematics
        pin.computeCollisions(kin.model, kin.data, self.model, self.data, kin.q_pin(q), False)
        found = set()
        for k, (i, j) in enumerate(self.pairs):
            if self.data.collisionResults[k].isCollision():
                a, b = self.owners[i], self.owners[j]
                found.add((a, b) if a < b else (b, a))
        return tuple(sorted(found))

    def allowing_contacts_at(self, q: npt.ArrayLike | Configuration) -> CollisionChecker:
        """A checker whose graph also allows every contact present at ``q`` (e.g. parts
        that overlap in a robot's rest pose), with the coal geometry reused."""
        graph = self.graph
        for a, b in self.colliding_pairs(q):
            graph = graph.allow_collision(a, b)
        return self.for_graph(graph)


def frames_in(pairs: Iterable[tuple[str, str]]) -> frozenset[str]:
    """The frames named in ``pairs``."""
    return frozenset(name for pair in pairs for name in pair)
