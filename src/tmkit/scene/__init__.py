"""The scene layer: scene files and URDF, the persistent scene graph, kinematics,
collision and compiled scenes.

Importing this package is cheap: the heavy parts (Pinocchio, coal, trimesh, yourdfpy,
lxml) are imported when first used (by :mod:`~tmkit.scene.kinematics`,
:mod:`~tmkit.scene.chain`, :mod:`~tmkit.scene.collision`, :mod:`~tmkit.scene.meshes`,
:mod:`~tmkit.scene.urdf`, :mod:`~tmkit.scene.srdf`).

The main entry points::

    from tmkit.scene import load_scene, load_compiled, write_compiled
    graph = load_scene(["config/scenes/baxter/baxter-blocks.robray"])   # -> SceneGraph
    q = graph.variables.default()                                       # -> Configuration
    T = graph.T_world("block_a", q)                                     # 4×4
    moved = graph.reparent("block_a", "end_effector_grasp", q)          # a new graph

    from tmkit.scene.kinematics import KinematicModel                   # Pinocchio
    chain = KinematicModel(graph).chain("base", "right_gripper")        # 7 variables
    from tmkit.scene.collision import CollisionChecker                  # coal
    CollisionChecker(graph).in_collision(chain.full_vector(q_arm))
    from tmkit.scene.realtime import RealtimeKinematics                 # execution loops

Conventions (used throughout):

* A transform ``T_a_b`` is a 4×4 homogeneous matrix (numpy float64, read-only when held
  by a value) that maps coordinates in frame ``b`` to coordinates in frame ``a``; so
  ``T_a_c = T_a_b @ T_b_c``. Quaternions are ``(x, y, z, w)``.
* Units are SI: metres, radians, seconds, kilograms.
* The global root of every scene graph is a frame named by ``SceneGraph.root``
  (``"world"`` unless chosen otherwise); it is not stored as a frame.
"""

from tmkit.scene.compiled import load_compiled, write_compiled
from tmkit.scene.compose import load_scene
from tmkit.scene.config import Configuration, Variable, VariableTable
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame, Inertial, Joint, JointKind, Limits
from tmkit.scene.geometry import (
    Box,
    Cone,
    Cylinder,
    Geometry,
    Grid,
    Mesh,
    MeshData,
    Shape,
    ShapeKind,
    Sphere,
)
from tmkit.scene.graph import SceneGraph, SceneMetadata

__all__ = [
    "Box",
    "Cone",
    "Configuration",
    "Cylinder",
    "Frame",
    "Geometry",
    "Grid",
    "Inertial",
    "Joint",
    "JointKind",
    "Limits",
    "Mesh",
    "MeshData",
    "SceneError",
    "SceneGraph",
    "SceneMetadata",
    "Shape",
    "ShapeKind",
    "Sphere",
    "Variable",
    "VariableTable",
    "load_compiled",
    "load_scene",
    "write_compiled",
]
