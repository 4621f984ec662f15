"""Pictures of a timeline's states, drawn offscreen with the scene's MuJoCo model.

A :class:`FrameRenderer` builds the model of the timeline's start scene
(:func:`tmkit.sim.build_model`; meshes and compiled models come from the simulation's
cache), turns each :class:`~tmkit.render.timeline.SceneState` into MuJoCo positions (every
joint from its variable: ``multiplier · value + offset``; every object's free joint from
its pose) and draws it with :class:`tmkit.sim.render.SceneRenderer` (EGL on the CPU:
``MUJOCO_GL=egl`` must be set before MuJoCo is first imported).

Cameras: ``fit`` (the default) is the overview camera re-placed so that everything drawn
in the given states is in view at the picture's aspect (:mod:`tmkit.render.camera`);
``overview`` is the simulation's own; any other camera of the model by name. The renderer
holds an OpenGL context: use it from one thread, and :meth:`FrameRenderer.close` it.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.render.camera import drawn_points, fitted_view
from tmkit.render.errors import RenderError
from tmkit.render.timeline import SceneState
from tmkit.scene.graph import SceneGraph
from tmkit.scene.packages import SearchPath
from tmkit.sim.mjcf import OVERVIEW_CAMERA, START_KEY
from tmkit.sim.options import SimOptions

FloatArray = npt.NDArray[np.float64]
Image = npt.NDArray[np.uint8]
FIT_CAMERA = "fit"
#: The largest picture (the simulation's offscreen buffer).
MAX_SIZE = SimOptions().max_image_size
MAX_SAMPLES = 8


@dataclass(frozen=True)
class View:
    """How pictures are drawn: ``width`` × ``height`` pixels, the ``camera`` (``fit``,
    ``overview`` or a camera of the model), whether lights cast ``shadows`` (about three
    times slower on the CPU), and the antialiasing ``samples`` per pixel (MuJoCo's
    ``offsamples``; on llvmpipe 2 and 4 cost the same, measured interleaved, and 0 about
    half as much with jagged edges)."""

    width: int = 640
    height: int = 480
    camera: str = FIT_CAMERA
    shadows: bool = False
    samples: int = 4

    def __post_init__(self) -> None:
        if not 0 <= self.samples <= MAX_SAMPLES:
            raise RenderError(
                f"{self.samples} samples per pixel",
                expected=f"0 (no antialiasing) .. {MAX_SAMPLES}",
            )
        max_w, max_h = MAX_SIZE
        if not (0 < self.width <= max_w and 0 < self.height <= max_h):
            raise RenderError(
                f"a picture of {self.width}×{self.height} pixels",
                expected=f"a width of 1..{max_w} and a height of 1..{max_h}",
            )


class FrameRenderer:
    """Draws states of one scene (see the module docstring)."""

    def __init__(
        self,
        graph: SceneGraph,
        objects: Sequence[str],
        view: View,
        *,
        movable_type: str = "moveable",
        cache_dir: Path | None = None,
        search_path: SearchPath | None = None,
    ) -> None:
        import mujoco

        from tmkit.sim import build_model
        from tmkit.sim.render import SceneRenderer, camera_names

        options = SimOptions(movable_type=movable_type, cache_dir=cache_dir)
        built = build_model(graph, options, search_path)
        # A model of our own: re-placing the camera must not touch the cached one.
        model = dataclasses.replace(built, mj_model=copy.copy(built.mj_model))
        model.mj_model.vis.quality.offsamples = view.samples
        self.model = model
        self.view = view
        cameras = (FIT_CAMERA, *camera_names(model))
        if view.camera not in cameras:
            raise RenderError(f"unknown camera '{view.camera}'", expected=one_of(cameras))
        m = model.mj_model
        self._camera = OVERVIEW_CAMERA if view.camera == FIT_CAMERA else view.camera
        self._camera_id = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, self._camera))
        key = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, START_KEY))
        self._qpos0 = np.array(m.key_qpos[key])
        tables = model.tables
        self._joint_qpos = tables.qpos
        self._variable = tables.variable_index
        self._multiplier = tables.multiplier
        self._offset = tables.offset
        entries = {o.name: o for o in tables.objects}
        # (index in the state's poses, qpos address) of every object the model moves
        self._objects = [(i, entries[n].qpos) for i, n in enumerate(objects) if n in entries]
        self._renderer = SceneRenderer(model, shadows=view.shadows)
        # MuJoCo lights the first picture after a camera is placed with the head light of
        # the camera before (a level off in a few pixels): draw that one and throw it away,
        # so that a state's picture never depends on what was drawn before it.
        self._primed = False

    def qpos(self, state: SceneState) -> FloatArray:
        """MuJoCo's positions for ``state``."""
        qpos = self._qpos0.copy()
        q = state.configuration
        qpos[self._joint_qpos] = self._multiplier * q[self._variable] + self._offset
        for index, address in self._objects:
            x, y, z, qx, qy, qz, qw = state.object_poses[index]
            qpos[address : address + 7] = (x, y, z, qw, qx, qy, qz)
        return qpos

    def fit(self, states: Sequence[SceneState]) -> None:
        """Place the ``fit`` camera so that everything drawn in ``states`` is in view (no
        effect for another camera)."""
        if self.view.camera != FIT_CAMERA or not states:
            return
        m = self.model.mj_model
        points = drawn_points(m, (self.qpos(s) for s in states))
        fovy = float(m.cam_fovy[self._camera_id])
        eye, quat = fitted_view(points, fovy, self.view.width, self.view.height)
        m.cam_pos[self._camera_id] = eye
        m.cam_quat[self._camera_id] = quat
        self._primed = False

    def render(self, state: SceneState) -> Image:
        """The picture (height × width × 3, RGB) of ``state``."""
        qpos, w, h = self.qpos(state), self.view.width, self.view.height
        if not self._primed:
            self._renderer.render(qpos, self._camera, w, h)
            self._primed = True
        return self._renderer.render(qpos, self._camera, w, h)

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def parse_size(text: str) -> tuple[int, int]:
    """``640x480`` (or ``640×480``) as (width, height); ``RenderError`` otherwise."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        width, height = (int(p) for p in parts)
    except ValueError:
        raise RenderError(f"size '{text}'", expected="WIDTHxHEIGHT, e.g. 640x480") from None
    View(width, height)  # checks the range
    return width, height
