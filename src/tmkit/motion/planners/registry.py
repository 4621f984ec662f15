"""The planners, by name.

Two kinds, said plainly because they behave differently:

* **OMPL's C++ planners**, from the ``ompl`` wheel's bindings (``ompl.geometric``):
  RRTConnect (the default), RRT, RRTstar, PRM, PRMstar, KPIECE1, BKPIECE1, LBKPIECE1,
  BITstar, InformedRRTstar, SORRTstar. The wheel also binds AORRTC, FMT and BFMT; they
  are left out: planning for the Baxter they ran far past their termination condition
  (AORRTC for minutes with a 1 s limit; FMT and BFMT, in their batch phase, 15–40 s with
  a 5 s limit), so they could be neither timed out nor cancelled reliably.
* **Ours**, written in Python as subclasses of OMPL's ``ompl.base.Planner`` (its state
  space, samplers, ``SpaceInformation.checkMotion``/``distance``, the termination
  condition, ``PathGeometric``): BiTRRT, LazyPRM, EST, SBL. The wheel's libompl has
  these too, but its bindings do not expose them (and it ships no headers to bind them).
  They follow the published algorithms; see each module's docstring for the paper.

Optimizing planners (RRTstar, PRMstar, BITstar, InformedRRTstar, SORRTstar) stop at
their first solution unless the settings ask to optimize. PRM and PRMstar search their
roadmap in a second thread inside OMPL, so their paths are not reproducible from the
seed (every other planner's are), and they get one goal state only: OMPL's second thread
adds any further goal states to the roadmap, which runs the Python validity checker
while holding the roadmap's lock, and the solving thread holds the GIL while it waits
for that lock (a deadlock, seen).
"""

from __future__ import annotations

from typing import Any

from tmkit.motion.errors import MotionError

DEFAULT_PLANNER = "RRTConnect"

OMPL_PLANNERS: tuple[str, ...] = (
    "RRTConnect",
    "RRT",
    "RRTstar",
    "PRM",
    "PRMstar",
    "KPIECE1",
    "BKPIECE1",
    "LBKPIECE1",
    "BITstar",
    "InformedRRTstar",
    "SORRTstar",
)
OUR_PLANNERS: tuple[str, ...] = ("BiTRRT", "LazyPRM", "EST", "SBL")
PLANNER_NAMES: tuple[str, ...] = OMPL_PLANNERS + OUR_PLANNERS

#: Planners whose ``setRange`` sets the longest extension (rad).
_RANGED = frozenset(
    {
        "RRTConnect",
        "RRT",
        "RRTstar",
        "KPIECE1",
        "BKPIECE1",
        "LBKPIECE1",
        "InformedRRTstar",
        "SORRTstar",
    }
)
#: Planners that grow threads inside OMPL (not reproducible from the seed).
THREADED = frozenset({"PRM", "PRMstar"})


def check_planner_name(name: str) -> str:
    """``name`` if it names a planner; else a :class:`MotionError` listing the names."""
    if name not in PLANNER_NAMES:
        raise MotionError(
            f"unknown motion planner '{name}'",
            expected="one of: " + ", ".join(PLANNER_NAMES),  # all of them, default first
        )
    return name


def make_planner(name: str, si: Any, planner_range: float | None = None) -> Any:
    """A new planner ``name`` on space information ``si``. ``planner_range`` (rad, the
    longest straight extension of tree planners) is OMPL's default when ``None``."""
    check_planner_name(name)
    if name in OUR_PLANNERS:
        if name == "BiTRRT":
            from tmkit.motion.planners.bitrrt import BiTRRT

            return BiTRRT(si, planner_range)
        if name == "LazyPRM":
            from tmkit.motion.planners.lazyprm import LazyPRM

            return LazyPRM(si, planner_range)
        if name == "EST":
            from tmkit.motion.planners.est import EST

            return EST(si, planner_range)
        from tmkit.motion.planners.sbl import SBL

        return SBL(si, planner_range)
    from ompl import geometric as og

    planner = getattr(og, name)(si)
    if planner_range is not None and name in _RANGED:
        planner.setRange(planner_range)
    return planner
