"""Masses for a scene received as a message: the inertia of the robot's links, from
its URDF text.

A scene graph sent over ROS (``tmkit_interfaces/SceneGraph``) carries frames, joints and
geometry but no inertia; the robot's URDF text (``/robot_description``, or the
``GetScene`` response) has it. :func:`with_urdf_inertia` imports the URDF with the scene
layer's importer (so names match frame for frame) and gives every frame that has no
inertia the inertia of the URDF frame of the same name. The text is kept in the cache
directory under its digest, since the importer reads files.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import replace
from pathlib import Path

from tmkit.errors import TmkitError
from tmkit.scene.graph import SceneGraph
from tmkit.scene.packages import SearchPath, default_search_path
from tmkit.sim.errors import SimError


def with_urdf_inertia(
    graph: SceneGraph,
    urdf_text: str,
    cache_dir: Path,
    search_path: SearchPath | None = None,
) -> SceneGraph:
    """``graph`` with the URDF's link inertia on frames that have none (unchanged when
    ``urdf_text`` is empty)."""
    if not urdf_text.strip():
        return graph
    from tmkit.scene.urdf import import_urdf

    path = _stored(urdf_text, cache_dir / "urdf")
    try:
        robot = import_urdf(
            path,
            root=graph.root,
            search_path=search_path or default_search_path(),
            meshes=None,
            display_name="robot_description",
        )
    except TmkitError as error:
        raise SimError(f"the robot description cannot be read: {error}") from None
    result = graph
    for frame in robot.frames:
        if frame.inertial is None:
            continue
        current = graph.get(frame.name)
        if current is not None and current.inertial is None:
            result = result.replace(replace(current, inertial=frame.inertial))
    return result


def _stored(text: str, directory: Path) -> Path:
    data = text.encode()
    path = directory / f"{hashlib.sha256(data).hexdigest()}.urdf"
    if path.is_file():
        return path
    try:
        directory.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.replace(temporary, path)
    except OSError as error:
        raise SimError(
            f"cannot store the robot description in {directory}: {error.strerror}",
            expected="a writable cache directory (parameter cache_dir)",
        ) from None
    return path
