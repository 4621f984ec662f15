"""Rendering on a thread of its own (no ROS imports).

An OpenGL context belongs to the thread that made it, and a 640×480 image takes about
0.1 s on these CPUs: too long to stall stepping. :class:`RenderWorker` keeps one
:class:`~tmkit.sim.render.SceneRenderer` on a dedicated thread (made at the first
request) and renders snapshots of the simulation's positions there; the service
callback waits for its image.
"""

from __future__ import annotations

import queue
import threading
from typing import Any

import numpy as np

from tmkit.errors import TmkitError
from tmkit.sim.model import SimModel
from tmkit_sim.runner import Reply


class RenderWorker:
    def __init__(self, model: SimModel, shadows: bool) -> None:
        self._model = model
        self._shadows = shadows
        self._jobs: queue.SimpleQueue[tuple[Any, Reply] | None] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    def check(self, camera: str, width: int, height: int) -> None:
        """Raise :class:`~tmkit.sim.errors.SimError` for a camera or size it cannot render."""
        from tmkit.sim.render import check_request

        check_request(self._model, camera, width, height)

    def render(self, qpos: np.ndarray, camera: str, width: int, height: int) -> Reply:
        with self._lock:
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="render", daemon=True)
                self._thread.start()
        reply = Reply()
        self._jobs.put(((qpos, camera, width, height), reply))
        return reply

    def stop(self) -> None:
        if self._thread is not None:
            self._jobs.put(None)
            self._thread.join(5.0)

    def _run(self) -> None:
        from tmkit.sim.render import SceneRenderer

        renderer: SceneRenderer | None = None
        while True:
            job = self._jobs.get()
            if job is None:
                break
            (qpos, camera, width, height), reply = job
            try:
                if renderer is None:
                    renderer = SceneRenderer(self._model, shadows=self._shadows)
                reply.value = renderer.render(qpos, camera, width, height)
            except TmkitError as error:
                reply.error = error.message
            except Exception as error:  # a GL failure must not end the thread
                reply.error = f"rendering failed: {type(error).__name__}: {error}"
            reply.done.set()
        if renderer is not None:
            renderer.close()
