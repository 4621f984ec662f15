"""Task–motion planning: the integrated, probabilistically complete loop.

- :func:`plan` runs the stage pipeline (setup → facts → ground → task/motion loop →
  verify) on a :class:`TmpProblem` with :class:`TmpOptions` and returns a
  :class:`TmpResult` (an :class:`Outcome`, the verified
  :class:`~tmkit.plan.model.TaskMotionPlan`, :class:`TmpStatistics`);
- :class:`ConstraintMode` says what a motion failure forbids;
- :class:`Progress` values are reported to a sink while it runs;
- :mod:`tmkit.tmp.inputs` reads the inputs as the original TMKit's command line took
  them (:func:`load_inputs`, :func:`sort_inputs`).

See :mod:`tmkit.tmp.loop` for the algorithm and docs/completeness.md for why it is
probabilistically complete.
"""

from tmkit.tmp.errors import TmpError
from tmkit.tmp.options import ConstraintMode, TmpOptions
from tmkit.tmp.outcome import Outcome, TmpResult
from tmkit.tmp.pipeline import plan
from tmkit.tmp.problem import TmpProblem
from tmkit.tmp.progress import Phase, Progress, ProgressSink
from tmkit.tmp.statistics import TmpStatistics

__all__ = [
    "ConstraintMode",
    "Outcome",
    "Phase",
    "Progress",
    "ProgressSink",
    "TmpError",
    "TmpOptions",
    "TmpProblem",
    "TmpResult",
    "TmpStatistics",
    "plan",
]
