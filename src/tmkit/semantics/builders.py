"""Operator builders: the small steps a refinement function composes into a fragment.

Each builder takes the fragment so far and returns a new one that extends it (after
the seed's Fig. 7b)::

    start = nop(scene, config, op)                       # the operator's start state
    above = motion_to_pose(start, RIGHT_ARM, T_above)    # a free motion (OMPL)
    down = cartesian(allow_touch(above, block, RIGHT_ARM), RIGHT_ARM, T_grasp)
    held = reparent(down, block, RIGHT_ARM.tip)          # grasp: the block moves along
    return translate(held, RIGHT_ARM, (0, 0, 0.08))      # a straight lift

The chain that moves is an :class:`Arm` named by each motion builder, so one semantics
may move different arms in different operators. A motion that cannot be found raises
:class:`~tmkit.semantics.errors.RefinementError` (the loop catches it); a request the
scene cannot mean (an unknown frame, a chain that does not exist) raises
:class:`~tmkit.semantics.errors.SemanticsError`. Units: m, rad; poses are 4×4
``T_world_tip`` or :class:`~tmkit.motion.PoseGoal` values.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from tmkit.errors import TmkitError
from tmkit.motion import MotionResult, PoseGoal
from tmkit.plan.model import AllowedContacts, Reparent, contact_pair
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.semantics.context import RefinementContext
from tmkit.semantics.errors import RefinementError, SemanticsError
from tmkit.semantics.fragment import Fragment


@dataclass(frozen=True)
class Arm:
    """A chain to move: ``root`` (a frame above its joints), ``tip`` (the frame placed at
    goals, e.g. a grasp frame), and ``touch_links``: the frames that may touch an object
    this arm grasps (its fingers)."""

    root: str
    tip: str
    touch_links: tuple[str, ...] = ()


class HasContext(Protocol):
    @property
    def context(self) -> RefinementContext | None: ...


def nop(scene: SceneGraph, config: Configuration, op: HasContext | None = None) -> Fragment:
    """The empty fragment at ``scene`` and ``config``: where a refinement starts. Pass the
    operator (the refinement function's third argument) so that motions can follow."""
    return Fragment.at(scene, config, op.context if op is not None else None)


def _context(prev: Fragment, what: str) -> RefinementContext:
    if prev.context is None:
        raise SemanticsError(
            f"{what}: this fragment has no motion planner",
            expected="a fragment that starts from nop(scene, config, op) inside a refinement",
        )
    return prev.context


def _extend(prev: Fragment, result: MotionResult) -> Fragment:
    if len(result.segment.waypoints) < 2:  # already there: nothing to move
        return Fragment(
            prev.initial_scene,
            prev.initial_config,
            prev.final_scene,
            result.final,
            prev.records,
            prev.context,
        )
    return prev.then_motion(result.segment, result.final)


def motion_to_pose(prev: Fragment, arm: Arm, goal: PoseGoal | npt.ArrayLike) -> Fragment:
    """A collision-free motion of ``arm`` bringing its tip to ``goal`` (a
    :class:`~tmkit.motion.PoseGoal`, or a 4×4 ``T_world_tip`` with full orientation)."""
    ctx = _context(prev, "motion_to_pose")
    scene, config = prev.final_scene, prev.final_config
    result = ctx.plan(
        f"motion of '{arm.tip}' to a pose",
        lambda s: ctx.planner.plan_to_pose(
            scene, config, arm.root, arm.tip, goal, settings=s, cancel=ctx.cancel
        ),
    )
    return _extend(prev, result)


def motion_to_configuration(
    prev: Fragment, arm: Arm, goal: Mapping[str, float] | Configuration | npt.ArrayLike
) -> Fragment:
    """A collision-free motion of ``arm``'s joints to ``goal`` (variable → value, a full
    configuration, or values in the chain's order; rad or m)."""
    ctx = _context(prev, "motion_to_configuration")
    scene, config = prev.final_scene, prev.final_config
    result = ctx.plan(
        f"motion of the chain to '{arm.tip}' to a configuration",
        lambda s: ctx.planner.plan_to_configuration(
            scene, config, arm.root, arm.tip, goal, settings=s, cancel=ctx.cancel
        ),
    )
    return _extend(prev, result)


def cartesian(prev: Fragment, arm: Arm, T_world_target: npt.ArrayLike) -> Fragment:
    """A straight-line motion of ``arm``'s tip from where it is to ``T_world_target``."""
    ctx = _context(prev, "cartesian")
    scene, config = prev.final_scene, prev.final_config
    result = ctx.plan(
        f"straight-line motion of '{arm.tip}'",
        lambda s: ctx.planner.plan_cartesian(
            scene, config, arm.root, arm.tip, T_world_target, settings=s, cancel=ctx.cancel
        ),
    )
    return _extend(prev, result)


def translate(prev: Fragment, arm: Arm, offset_world: npt.ArrayLike) -> Fragment:
    """A straight-line motion of ``arm``'s tip by ``offset_world`` (m, world axes),
    keeping its orientation (an approach or a lift)."""
    ctx = _context(prev, "translate")
    scene, config = prev.final_scene, prev.final_config
    offset = np.asarray(offset_world, dtype=np.float64)
    result = ctx.plan(
        f"straight-line motion of '{arm.tip}' by {np.round(offset, 4).tolist()} m",
        lambda s: ctx.planner.translate(
            scene, config, arm.root, arm.tip, offset, settings=s, cancel=ctx.cancel
        ),
    )
    return _extend(prev, result)


def reparent(prev: Fragment, frame: str, new_parent: str) -> Fragment:
    """``frame`` moved under ``new_parent`` keeping its absolute pose (a grasp when the
    new parent is a gripper frame, a release when it is a surface or another object)."""
    try:
        scene = prev.final_scene.reparent(frame, new_parent, prev.final_config)
    except TmkitError as error:
        raise SemanticsError(f"reparent: {error.message}", expected=error.expected) from None
    return prev.then_reparent(Reparent(frame, new_parent), scene)


def _links(links: Arm | Iterable[str]) -> tuple[str, ...]:
    return links.touch_links if isinstance(links, Arm) else tuple(links)


def _check_frames(scene: SceneGraph, names: Iterable[str], what: str) -> None:
    for name in names:
        if name not in scene:
            raise SemanticsError(f"{what}: unknown frame '{name}'")


def allow_touch(prev: Fragment, frame: str, links: Arm | Iterable[str]) -> Fragment:
    """``frame`` may touch ``links`` (an arm's touch links) from now on: the contacts of
    a grasp. The allowed pairs are part of the scene graph, and the change is a segment
    of the plan (execution tells the live scene); plan verification checks each motion
    with the pairs allowed when it was planned."""
    names = _links(links)
    scene = prev.final_scene
    _check_frames(scene, (frame, *names), "allow_touch")
    new = tuple(
        p for p in (contact_pair(frame, n) for n in names) if p not in scene.allowed_collisions
    )
    return prev.then_contacts(AllowedContacts(allow=new))


def end_touch(prev: Fragment, frame: str, links: Arm | Iterable[str]) -> Fragment:
    """The contacts allowed by :func:`allow_touch` end (after a release and retreat)."""
    names = _links(links)
    scene = prev.final_scene
    _check_frames(scene, (frame, *names), "end_touch")
    ended = tuple(
        p for p in (contact_pair(frame, n) for n in names) if p in scene.allowed_collisions
    )
    return prev.then_contacts(AllowedContacts(end=ended))


def fail(message: str, colliding_frames: Iterable[tuple[str, str]] = ()) -> RefinementError:
    """A :class:`RefinementError` to raise from a refinement function (``raise
    fail("no free place")``)."""
    return RefinementError(message, colliding_frames=tuple(colliding_frames))
