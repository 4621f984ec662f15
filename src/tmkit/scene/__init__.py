"""The scene layer: scene files and URDF, the persistent scene graph, kinematics,
collision and compiled scenes.

Importing this package is cheap: the heavy parts (Pinocchio, coal, trimesh, yourdfpy)
are imported by the modules that need them (:mod:`~tmkit.scene.kinematics`,
:mod:`~tmkit.scene.collision`, :mod:`~tmkit.scene.meshes`, :mod:`~tmkit.scene.urdf`).

Conventions (used throughout):

* A transform ``T_a_b`` is a 4×4 homogeneous matrix (numpy float64, read-only when held
  by a value) that maps coordinates in frame ``b`` to coordinates in frame ``a``; so
  ``T_a_c = T_a_b @ T_b_c``. Quaternions are ``(x, y, z, w)``.
* Units are SI: metres, radians, seconds, kilograms.
* The global root of every scene graph is a frame named by ``SceneGraph.root``
  (``"world"`` unless chosen otherwise); it is not stored as a frame.
"""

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
]
