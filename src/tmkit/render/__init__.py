"""The pictures of a run: a video of the execution, a contact sheet of its key frames, and
plots of tracking error and loop timing, from a plan file or from an MCAP recording.

Importing this package is cheap: MuJoCo, Pillow, matplotlib and the MCAP decoder are
imported when first used. The main entry points::

    from tmkit.render import RenderOptions, render_plan_file, render_recording

    report = render_recording("out/recording.mcap", Path("out"))         # scene from the file
    report = render_plan_file("plan.tmp", ["scene.robray"], Path("out"), RenderOptions(fps=10))
    report.outputs, report.key_frames, report.seconds_per_picture

    # the parts, for other uses
    from tmkit.render.plan_replay import replay_plan          # plan + scene -> Timeline
    from tmkit.render.recorded import read_run                # MCAP -> RecordedRun
    from tmkit.render.frames import FrameRenderer, View       # SceneState -> RGB picture
    from tmkit.render.job import render_timeline              # Timeline -> files

Offscreen rendering needs ``MUJOCO_GL=egl`` (set by ``scripts/env.sh`` and by the
``tmkit render`` command) before MuJoCo is first imported. Conventions are the scene
layer's: SI units, poses in the scene's root frame, quaternions ``x y z w``.
"""

from tmkit.render.errors import RenderError
from tmkit.render.frames import View
from tmkit.render.job import (
    RenderOptions,
    RenderReport,
    render_plan_file,
    render_recording,
    render_timeline,
)
from tmkit.render.sheet import SheetLayout
from tmkit.render.timeline import KeyFrame, KeyKind, SceneState, Timeline

__all__ = [
    "KeyFrame",
    "KeyKind",
    "RenderError",
    "RenderOptions",
    "RenderReport",
    "SceneState",
    "SheetLayout",
    "Timeline",
    "View",
    "render_plan_file",
    "render_recording",
    "render_timeline",
]
