"""Build the MuJoCo model of a scene graph, with the name tables the simulation needs.

:func:`build_model` plans the bodies (:mod:`tmkit.sim.layout`), perturbs the objects'
start poses (:mod:`tmkit.sim.perturb`), converts the meshes through the content-keyed
cache (:mod:`tmkit.sim.mesh_cache`), writes the MJCF (:mod:`tmkit.sim.mjcf`) and
compiles it. After compiling it fills the ``start`` keyframe, lays the floor under the
lowest static geometry and places the overview camera over the whole scene; the result
is saved as a binary model (.mjb) keyed by the MJCF text and MuJoCo's version, so a
second start with the same scene and settings loads in milliseconds.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tmkit.errors import one_of
from tmkit.scene.config import Configuration
from tmkit.scene.geometry import Mesh
from tmkit.scene.graph import SceneGraph
from tmkit.scene.packages import SearchPath, default_search_path
from tmkit.scene.transforms import matrix_to_quaternion
from tmkit.sim.camera import overview
from tmkit.sim.errors import SimError
from tmkit.sim.layout import ModelLayout, plan_bodies
from tmkit.sim.mesh_cache import MeshCache
from tmkit.sim.mjcf import FLOOR, OVERVIEW_CAMERA, START_KEY, write_mjcf
from tmkit.sim.options import SimOptions
from tmkit.sim.perturb import perturb
from tmkit.sim.tables import ModelTables, tables_of

#: Bump when the steps after compiling change, so cached binary models are rebuilt.
PLACEMENT_VERSION = "placement-v2"


@dataclass(frozen=True)
class BuildReport:
    """How a build went: wall time (s), meshes converted and found in the cache, and
    whether the compiled model came from the cache."""

    seconds: float
    meshes_converted: int
    meshes_reused: int
    model_cached: bool
    model_key: str


@dataclass(frozen=True, eq=False)
class SimModel:
    """A compiled MuJoCo model of a scene with its name tables.

    ``mj_model`` is the ``mujoco.MjModel`` (treat as read-only; each
    :class:`~tmkit.sim.simulation.Simulation` holds its own ``MjData``); ``graph`` the
    scene it was built from, ``start`` the start configuration, ``layout`` the body plan,
    ``tables`` the indices of joints, servos, objects, sites and welds; ``mjcf`` the text.
    """

    mj_model: Any
    graph: SceneGraph
    start: Configuration
    layout: ModelLayout
    tables: ModelTables
    options: SimOptions
    mjcf: str
    report: BuildReport

    @property
    def timestep(self) -> float:
        return float(self.mj_model.opt.timestep)


def start_configuration(graph: SceneGraph, options: SimOptions) -> Configuration:
    """The scene's start configuration with ``options.start_positions`` applied."""
    table = graph.variables
    values: dict[str, float] = {}
    for name, value in options.start_positions:
        if name not in table:
            raise SimError(
                f"start_positions names '{name}', which is not a variable of the scene",
                expected=one_of(table.names),
            )
        variable = table[name]
        if not variable.lower <= value <= variable.upper:
            raise SimError(
                f"start_positions.{name} is {value}, outside its limits",
                expected=f"a value in [{variable.lower}, {variable.upper}]",
            )
        values[name] = value
    return table.default().with_values(values)


def build_model(
    graph: SceneGraph, options: SimOptions, search_path: SearchPath | None = None
) -> SimModel:
    """The MuJoCo model of ``graph`` (see the module docstring); :class:`SimError` for a
    scene MuJoCo cannot simulate (a missing mesh, a bad setting, a compile error)."""
    import mujoco

    began = time.perf_counter()
    start = start_configuration(graph, options)
    layout = plan_bodies(graph, options.movable_type, start)
    layout = perturb(layout, options.object_offsets, options.random_offset, options.seed)
    cache = MeshCache(options.resolved_cache_dir, search_path or default_search_path())
    mesh_files: dict[tuple[str, int], tuple[str, str]] = {}
    for body in layout.bodies:
        for placed in body.geometry:
            if isinstance(placed.geometry.shape, Mesh):
                what = f"frame '{placed.frame}' geometry {placed.index}"
                converted = cache.get(placed.geometry.shape, what)
                mesh_files[(placed.frame, placed.index)] = (str(converted.file), converted.sha256)
    mjcf = write_mjcf(layout, options, mesh_files)
    # The key covers what goes into the model after compiling: the start configuration.
    start_text = " ".join(f"{v:.17g}" for v in start.vector)
    digest = hashlib.sha256(
        f"{mujoco.mj_versionString()}\n{PLACEMENT_VERSION}\n{start_text}\n{mjcf}".encode()
    ).hexdigest()
    binary = options.resolved_cache_dir / "mujoco" / "models" / f"{digest}.mjb"
    model = _load_binary(binary)
    cached = model is not None
    if model is None:
        try:
            model = mujoco.MjModel.from_xml_string(mjcf)
        except ValueError as error:
            raise SimError(
                f"MuJoCo cannot compile the scene's model: {error}",
                expected="a scene of valid shapes, meshes and joint limits",
            ) from None
        tables = tables_of(model, graph, layout)
        _fill_start(model, tables, start, layout)
        _place_floor_and_camera(model, tables)
        _save_binary(model, binary)
    tables = tables_of(model, graph, layout)
    report = BuildReport(time.perf_counter() - began, cache.converted, cache.reused, cached, digest)
    return SimModel(model, graph, start, layout, tables, options, mjcf, report)


def _fill_start(model: Any, tables: ModelTables, start: Configuration, layout: ModelLayout) -> None:
    key = _id(model, "key", START_KEY)
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    for joint in tables.joints:
        value = joint.multiplier * start.vector[joint.variable_index] + joint.offset
        qpos[joint.qpos] = value
        ctrl[joint.actuator] = value
    for obj in tables.objects:
        T = layout.body(obj.name).T_parent_body
        qpos[obj.qpos : obj.qpos + 3] = T[:3, 3]
        qx, qy, qz, qw = matrix_to_quaternion(T[:3, :3])
        qpos[obj.qpos + 3 : obj.qpos + 7] = (qw, qx, qy, qz)
    model.key_qpos[key] = qpos  # (qpos0 stays: MuJoCo measures joint angles from it)
    model.key_ctrl[key] = ctrl


def _place_floor_and_camera(model: Any, tables: ModelTables) -> None:
    """The floor under the lowest static geometry (or all geometry), and the overview
    camera over the bounding box of everything drawn, at the start state."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, _id(model, "key", START_KEY))
    mujoco.mj_forward(model, data)
    floor_body = _id(model, "body", FLOOR)
    lows, highs, static_lows = [], [], []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if body == floor_body:
            continue
        points = _geometry_points(model, g)
        R = data.geom_xmat[g].reshape(3, 3)
        world = points @ R.T + data.geom_xpos[g]
        lows.append(world.min(axis=0))
        highs.append(world.max(axis=0))
        if model.body_weldid[body] == 0:
            static_lows.append(float(lows[-1][2]))
    if not lows:
        return
    lower, upper = np.min(lows, axis=0), np.max(highs, axis=0)
    model.body_pos[floor_body][2] = min(static_lows) if static_lows else lower[2]
    camera = _id(model, "camera", OVERVIEW_CAMERA)
    eye, R = overview(lower, upper, float(model.cam_fovy[camera]))
    model.cam_pos[camera] = eye
    qx, qy, qz, qw = matrix_to_quaternion(R)
    model.cam_quat[camera] = (qw, qx, qy, qz)


def _geometry_points(model: Any, geom: int) -> np.ndarray:
    """Points of geometry ``geom`` in its frame whose bounding box is the geometry's:
    a mesh's vertices, else the corners of its local bounding box."""
    import mujoco

    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = int(model.geom_dataid[geom])
        start, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
        # MuJoCo re-centres mesh vertices and moves the geom frame to match
        return np.asarray(model.mesh_vert[start : start + count], dtype=np.float64)
    centre, half = model.geom_aabb[geom][:3], model.geom_aabb[geom][3:]
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    return centre + signs * half


def _id(model: Any, kind: str, name: str) -> int:
    import mujoco

    index = int(mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name))
    if index < 0:
        raise SimError(f"the model has no {kind} '{name}'")
    return index


def _load_binary(path: Path) -> Any | None:
    import mujoco

    if not path.is_file():
        return None
    try:
        return mujoco.MjModel.from_binary_path(str(path))
    except (ValueError, OSError):  # a stale or damaged cache entry: rebuild it
        return None


def _save_binary(model: Any, path: Path) -> None:
    import mujoco

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        os.close(handle)
    except OSError:
        return  # the cache is an optimisation: an unwritable one only costs time
    try:
        mujoco.mj_saveModel(model, temporary, None)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
