"""Motion planners by name: OMPL's C++ planners from its bindings, and our own Python
implementations (BiTRRT, LazyPRM, EST, SBL) on OMPL's planner API.

Importing this package does not import OMPL; :func:`~tmkit.motion.planners.registry.make_planner`
does, when a planner is made.
"""

from tmkit.motion.planners.registry import (
    DEFAULT_PLANNER,
    OMPL_PLANNERS,
    OUR_PLANNERS,
    PLANNER_NAMES,
    check_planner_name,
    make_planner,
)

__all__ = [
    "DEFAULT_PLANNER",
    "OMPL_PLANNERS",
    "OUR_PLANNERS",
    "PLANNER_NAMES",
    "check_planner_name",
    "make_planner",
]
