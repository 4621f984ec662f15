"""Measured object poses (the simulation's /sim/object_poses, a perception stand-in),
kept as the latest ``T_world_object`` of each frame with its arrival time."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from tmkit.scene.transforms import from_translation_quaternion

FloatArray = npt.NDArray[np.float64]


class ObjectPoses:
    """Latest poses by frame name, in the frame ``root`` (others are ignored)."""

    def __init__(self, root: str, max_age: float = 0.5) -> None:
        self.root = root
        self.max_age = max_age
        self._poses: dict[str, tuple[FloatArray, float]] = {}
        self._lock = threading.Lock()
        self.ignored_parents: set[str] = set()

    def update(self, transforms: Iterable[object]) -> None:
        """From geometry_msgs/TransformStamped values (the subscription callback)."""
        now = time.monotonic()
        fresh = {}
        for stamped in transforms:
            parent = stamped.header.frame_id or self.root  # type: ignore[attr-defined]
            if parent != self.root:
                self.ignored_parents.add(parent)
                continue
            t = stamped.transform.translation  # type: ignore[attr-defined]
            r = stamped.transform.rotation  # type: ignore[attr-defined]
            T = from_translation_quaternion((t.x, t.y, t.z), (r.x, r.y, r.z, r.w))
            fresh[str(stamped.child_frame_id)] = (np.array(T), now)  # type: ignore[attr-defined]
        with self._lock:
            self._poses.update(fresh)

    def pose(self, frame: str) -> FloatArray | None:
        """``T_world_frame`` if measured within ``max_age`` s, else ``None``."""
        with self._lock:
            entry = self._poses.get(frame)
        if entry is None or time.monotonic() - entry[1] > self.max_age:
            return None
        return entry[0]

    def names(self) -> list[str]:
        with self._lock:
            return sorted(self._poses)
