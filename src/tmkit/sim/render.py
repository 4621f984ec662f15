"""Offscreen images of the simulated scene (MuJoCo's renderer; EGL works on these CPUs).

A :class:`SceneRenderer` draws a snapshot of the simulation's positions (``qpos``)
from a named camera: the overview camera the model builder placed over the robot and
the tables (``""`` or ``"overview"``), or any other camera of the model. It shows the
drawn geometry (groups 0 and 2), not the collision-only primitives or the frame sites.

The OpenGL context belongs to the thread that first renders: use a renderer from one
thread only. Offscreen rendering needs ``MUJOCO_GL=egl`` (or ``osmesa``) set before
MuJoCo is first imported, and Mesa's EGL (Debian: libegl1, libegl-mesa0,
libgl1-mesa-dri); ``MESA_SHADER_CACHE_DISABLE=true`` keeps Mesa from writing a cache
under ``$HOME``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from tmkit.errors import one_of
from tmkit.sim.errors import SimError
from tmkit.sim.mjcf import GROUP_BOTH, GROUP_VISUAL, OVERVIEW_CAMERA
from tmkit.sim.model import SimModel

DEFAULT_SIZE = (640, 480)
Image = npt.NDArray[np.uint8]


def camera_names(model: SimModel) -> tuple[str, ...]:
    """The cameras of ``model`` (the overview camera first)."""
    import mujoco

    m = model.mj_model
    return tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(m.ncam))


def check_request(model: SimModel, camera: str, width: int, height: int) -> tuple[str, int, int]:
    """The camera and size a request means (``""`` and 0 filled in with the overview
    camera and 640×480), or a :class:`SimError` naming what is wrong."""
    name = camera or OVERVIEW_CAMERA
    cameras = camera_names(model)
    if name not in cameras:
        raise SimError(f"unknown camera '{camera}'", expected=one_of(cameras))
    w, h = (width or DEFAULT_SIZE[0]), (height or DEFAULT_SIZE[1])
    max_w, max_h = model.options.max_image_size
    if not (0 < w <= max_w and 0 < h <= max_h):
        raise SimError(
            f"image size {w}×{h} is out of range",
            expected=f"a width of 1..{max_w} and a height of 1..{max_h} pixels (0: default)",
        )
    return name, w, h


class SceneRenderer:
    """Renders snapshots of one model (see the module docstring)."""

    def __init__(self, model: SimModel, shadows: bool = False) -> None:
        import mujoco

        self._mujoco = mujoco
        self._model = model
        self._m = model.mj_model
        self._data = mujoco.MjData(self._m)
        self._shadows = shadows
        self._renderer: Any = None
        self._size = (0, 0)
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[GROUP_BOTH] = 1
        self._option.geomgroup[GROUP_VISUAL] = 1
        self._option.sitegroup[:] = 0

    def check(self, camera: str, width: int, height: int) -> tuple[str, int, int]:
        """The camera and size a request means (see :func:`check_request`)."""
        return check_request(self._model, camera, width, height)

    def render(
        self, qpos: npt.ArrayLike, camera: str = "", width: int = 0, height: int = 0
    ) -> Image:
        """An RGB image (height × width × 3, uint8) of the scene at positions ``qpos``."""
        mujoco = self._mujoco
        name, w, h = self.check(camera, width, height)
        positions = np.asarray(qpos, dtype=np.float64)
        if positions.shape != (self._m.nq,):
            raise SimError(
                f"a snapshot of {positions.size} positions for a model of {self._m.nq}",
                expected=f"{self._m.nq} positions (the model's qpos)",
            )
        renderer = self._renderer_of(w, h)
        self._data.qpos[:] = positions
        mujoco.mj_kinematics(self._m, self._data)
        mujoco.mj_camlight(self._m, self._data)
        renderer.update_scene(self._data, camera=name, scene_option=self._option)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self._shadows
        return np.array(renderer.render(), dtype=np.uint8)

    def _renderer_of(self, width: int, height: int) -> Any:
        if self._renderer is not None and self._size == (width, height):
            return self._renderer
        self.close()
        try:
            self._renderer = self._mujoco.Renderer(self._m, height=height, width=width)
        except Exception as error:  # the GL backends raise many kinds
            raise SimError(
                f"offscreen rendering is not available: {error}",
                expected="MUJOCO_GL=egl with Mesa's EGL installed (libegl1, libegl-mesa0, "
                "libgl1-mesa-dri)",
            ) from None
        self._size = (width, height)
        return self._renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
