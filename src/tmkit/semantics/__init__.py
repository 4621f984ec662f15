"""Domain semantics: how task states and operators relate to scenes and motion.

A semantics file (Python) tells the planner, for a PDDL domain,

- the **objects** of a scene and the **facts** that hold in it (and the goal facts of a
  goal scene), as nested prefix lists (``["ON", "block_a", "block_b"]``);
- how to **refine** each operator into motion: a function ``(scene, config, op)`` that
  composes operator builders into a :class:`Fragment` or raises
  :class:`RefinementError`;
- optionally, for a failed operator, the partial **state** to forbid it in, from the
  frames seen in collision.

The API (after the seed's Fig. 7b), in one import::

    from tmkit.semantics import (Semantics, Arm, nop, motion_to_pose,
        motion_to_configuration, cartesian, translate, reparent, allow_touch, end_touch,
        tf_abs, tf_rel, frames_of_type, mangle, fail)

:func:`load_semantics` loads such a file, or an original TMKit script that imports
``tmsmtpy`` and ``aminopy`` (run unchanged; :mod:`tmkit.semantics.legacy`).
:func:`task_problem` computes the task problem of a start and a goal scene.
"""

from tmkit.motion import Orientation, PoseGoal
from tmkit.semantics.builders import (
    Arm,
    allow_touch,
    cartesian,
    end_touch,
    fail,
    motion_to_configuration,
    motion_to_pose,
    nop,
    reparent,
    translate,
)
from tmkit.semantics.context import RefinementContext
from tmkit.semantics.errors import RefinementError, SemanticsError
from tmkit.semantics.facts import task_problem
from tmkit.semantics.fragment import Fragment, SegmentRecord
from tmkit.semantics.grasping import angle_between, failed, raised, top_down
from tmkit.semantics.loader import load_semantics
from tmkit.semantics.names import action_text, grid_index, mangle, unmangle
from tmkit.semantics.queries import (
    box_of,
    frame,
    frames_of_type,
    inverse_of,
    tf_abs,
    tf_rel,
    transform,
    yaw_of,
)
from tmkit.semantics.registry import DomainSemantics, OperatorCall, Semantics

__all__ = [
    "Arm",
    "DomainSemantics",
    "Fragment",
    "OperatorCall",
    "Orientation",
    "PoseGoal",
    "RefinementContext",
    "RefinementError",
    "SegmentRecord",
    "Semantics",
    "SemanticsError",
    "action_text",
    "allow_touch",
    "angle_between",
    "box_of",
    "cartesian",
    "end_touch",
    "fail",
    "failed",
    "frame",
    "frames_of_type",
    "grid_index",
    "inverse_of",
    "load_semantics",
    "mangle",
    "motion_to_configuration",
    "motion_to_pose",
    "nop",
    "raised",
    "reparent",
    "task_problem",
    "tf_abs",
    "tf_rel",
    "top_down",
    "transform",
    "translate",
    "unmangle",
    "yaw_of",
]
