"""The pictures of a run, from a plan file or from an MCAP recording: first, the run as a
timeline of scene states with its key frames.

Importing this package is cheap: the MCAP decoder is imported when first used.

    from tmkit.render.plan_replay import replay_plan          # plan + scene -> Timeline
    from tmkit.render.recorded import read_run                # MCAP -> RecordedRun

Conventions are the scene layer's: SI units, poses in the scene's root frame, quaternions
``x y z w``.
"""

from tmkit.render.errors import RenderError
from tmkit.render.timeline import KeyFrame, KeyKind, SceneState, Timeline

__all__ = ["KeyFrame", "KeyKind", "RenderError", "SceneState", "Timeline"]
