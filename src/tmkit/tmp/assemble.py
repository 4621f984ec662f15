"""A task–motion plan from the refined operators of a task plan.

Each task operator becomes a :class:`~tmkit.plan.model.PlanStep` whose action is written
as the original did (mangled names split: ``PUT-DOWN block_c front_table -2 -2``) and
whose segments are those of its fragment, in order. The plan starts from the start
configuration of every variable of the start scene, and its header names the inputs.
"""

from __future__ import annotations

from collections.abc import Sequence

from tmkit.plan.model import PlanHeader, PlanStep, StartConfiguration, TaskMotionPlan
from tmkit.scene.config import Configuration
from tmkit.semantics.names import action_text
from tmkit.tmp.refine import RefinedStep


def assemble(
    start_config: Configuration, steps: Sequence[RefinedStep], header: PlanHeader
) -> TaskMotionPlan:
    """The plan of ``steps`` from ``start_config``."""
    start = StartConfiguration(start_config.table.names, start_config.vector)
    return TaskMotionPlan(
        steps=tuple(
            PlanStep(action_text(s.operator.name, s.operator.args), s.fragment.segments)
            for s in steps
        ),
        start=start,
        header=header,
    )
