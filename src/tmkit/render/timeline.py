"""What the pictures show: the scene over time, as samples, and the moments worth a picture.

A :class:`Timeline` is the start scene (geometry and variables), samples of the robot's
configuration and of every movable object's pose at increasing times, and its
:class:`KeyFrame` s: the initial state, each grasp and release (a reparent of an object),
and the final state. Plans (:mod:`tmkit.render.plan_replay`) and recordings
(:mod:`tmkit.render.recorded`) both become timelines, so everything downstream (frames,
video, contact sheet) is the same for either.

Between samples, configurations are interpolated linearly and object poses by position
(linearly) and orientation (normalized linear blend of the quaternions, the shorter way):
samples are dense (tens of ms apart), so this is what the samples show. Times in s from the
timeline's start; poses in the scene's root frame as ``x y z qx qy qz qw`` (m).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tmkit.render.errors import RenderError
from tmkit.scene.graph import SceneGraph

FloatArray = npt.NDArray[np.float64]
#: The highest frame rate: GIF delays are whole hundredths of a second, 2 at the least.
MAX_FPS = 50.0


class KeyKind(enum.Enum):
    INITIAL = "initial"
    GRASP = "grasp"
    RELEASE = "release"
    FINAL = "final"


@dataclass(frozen=True)
class KeyFrame:
    """A moment of the timeline worth a picture: ``time`` (s), its ``kind``, ``label``
    (the task action, e.g. ``PICK-UP glass_1 shelf 0 1``, or ``initial state``), and for a
    grasp or release the ``frame`` that moved and its ``new_parent``."""

    time: float
    kind: KeyKind
    label: str
    frame: str = ""
    new_parent: str = ""

    @property
    def event(self) -> str:
        """What happens, in words: ``grasp glass_1 (end_effector_grasp)``, ``initial``."""
        if self.kind in (KeyKind.GRASP, KeyKind.RELEASE):
            return f"{self.kind.value} {self.frame} ({self.new_parent})"
        return f"{self.kind.value} state"


@dataclass(frozen=True, eq=False)
class SceneState:
    """The scene at one time: the configuration vector (the graph's variable order, rad or
    m) and the poses of the timeline's objects (k × 7: x y z qx qy qz qw, root frame)."""

    time: float
    configuration: FloatArray
    object_poses: FloatArray


def _frozen(values: npt.ArrayLike, shape_what: str) -> FloatArray:
    array = np.array(values, dtype=np.float64)
    if not np.all(np.isfinite(array)):
        raise RenderError(f"{shape_what} hold a value that is not finite (NaN or inf)")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Timeline:
    """Samples of a run (see the module docstring). ``times`` (n,) strictly increasing
    from 0; ``configurations`` (n, variables); ``object_poses`` (n, len(objects), 7);
    ``source`` names the plan file or recording the timeline came from."""

    graph: SceneGraph
    times: FloatArray
    configurations: FloatArray
    objects: tuple[str, ...]
    object_poses: FloatArray
    key_frames: tuple[KeyFrame, ...]
    source: str

    def __post_init__(self) -> None:
        times = _frozen(self.times, "sample times")
        n = times.shape[0]
        if times.ndim != 1 or n == 0 or times[0] != 0.0 or np.any(np.diff(times) <= 0.0):
            raise RenderError(
                f"{self.source}: sample times must start at 0 and increase",
                expected="at least one sample",
            )
        variables = len(self.graph.variables)
        q = _frozen(self.configurations, "configurations")
        if q.shape != (n, variables):
            raise RenderError(
                f"{self.source}: configurations of shape {q.shape} for {n} samples",
                expected=f"({n}, {variables}): one value per variable of the scene",
            )
        poses = _frozen(self.object_poses, "object poses")
        if poses.shape != (n, len(self.objects), 7):
            raise RenderError(
                f"{self.source}: object poses of shape {poses.shape}",
                expected=f"({n}, {len(self.objects)}, 7)",
            )
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "configurations", q)
        object.__setattr__(self, "object_poses", poses)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def state_at(self, t: float) -> SceneState:
        """The scene at time ``t`` (s; clamped to the timeline)."""
        times = self.times
        t = min(max(float(t), 0.0), self.duration)
        i = int(np.searchsorted(times, t, side="right")) - 1
        if i >= len(times) - 1:
            return SceneState(t, self.configurations[-1], self.object_poses[-1])
        u = (t - times[i]) / (times[i + 1] - times[i])
        q = (1.0 - u) * self.configurations[i] + u * self.configurations[i + 1]
        return SceneState(t, q, blend_poses(self.object_poses[i], self.object_poses[i + 1], u))

    def key_states(self) -> tuple[SceneState, ...]:
        """The scene at each key frame, in order."""
        return tuple(self.state_at(k.time) for k in self.key_frames)


def blend_poses(a: FloatArray, b: FloatArray, u: float) -> FloatArray:
    """Poses (k × 7) a fraction ``u`` of the way from ``a`` to ``b``: positions linearly,
    quaternions by normalized linear blend along the shorter arc."""
    out = np.empty_like(a)
    out[:, :3] = (1.0 - u) * a[:, :3] + u * b[:, :3]
    qa, qb = a[:, 3:], b[:, 3:]
    sign = np.where(np.sum(qa * qb, axis=1) < 0.0, -1.0, 1.0)[:, None]
    q = (1.0 - u) * qa + u * sign * qb
    norms = np.linalg.norm(q, axis=1, keepdims=True)
    out[:, 3:] = q / np.where(norms > 0.0, norms, 1.0)
    return out


@dataclass(frozen=True)
class FrameSchedule:
    """The times (s) of a video's frames and the rate they play at (frames/s).
    ``speedup`` is how much faster than real time the video plays (1: real time)."""

    times: FloatArray
    fps: float

    @property
    def speedup(self) -> float:
        if len(self.times) < 2:
            return 1.0
        return float(self.times[1] - self.times[0]) * self.fps


def frame_schedule(duration: float, fps: float, max_frames: int) -> FrameSchedule:
    """Frames every 1/``fps`` s over ``duration`` (s) in real time, or, when that would be
    more than ``max_frames``, ``max_frames`` frames spread evenly over it (a time-lapse).
    The first frame is at 0 and, when time-lapsed, the last one at ``duration``."""
    if not (math.isfinite(fps) and 0.0 < fps <= MAX_FPS):
        raise RenderError(f"a frame rate of {fps} frames/s", expected=f"0 < fps <= {MAX_FPS:g}")
    if max_frames < 1:
        raise RenderError(f"at most {max_frames} frames", expected="max_frames >= 1")
    if not (math.isfinite(duration) and duration >= 0.0):
        raise RenderError(f"a duration of {duration} s", expected="a finite duration >= 0")
    count = math.floor(duration * fps + 1e-9) + 1
    if count <= max_frames:
        times = np.arange(count, dtype=np.float64) / fps
    elif max_frames == 1:
        times = np.zeros(1)
    else:
        times = np.linspace(0.0, duration, max_frames)
    times.setflags(write=False)
    return FrameSchedule(times, float(fps))
