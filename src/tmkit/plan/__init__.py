"""Task-motion plans: the value types, and the line-based ``.tmp`` plan-file format."""

from tmkit.plan.errors import PlanError
from tmkit.plan.model import (
    AllowedContacts,
    MotionSegment,
    PlanHeader,
    PlanStep,
    Reparent,
    Segment,
    StartConfiguration,
    TaskMotionPlan,
)
from tmkit.plan.text import format_plan, parse_plan, read_plan, write_plan

__all__ = [
    "AllowedContacts",
    "MotionSegment",
    "PlanError",
    "PlanHeader",
    "PlanStep",
    "Reparent",
    "Segment",
    "StartConfiguration",
    "TaskMotionPlan",
    "format_plan",
    "parse_plan",
    "read_plan",
    "write_plan",
]
