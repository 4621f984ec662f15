"""A plan checked against the controller, the scene and the measured state, compiled
into the items the execution runs: motions (timed, with their workspace tasks),
reparents (grasps, releases, or plain moves of a frame) and changes of the contacts the
scene allows (which the execution passes on to the live scene).

:func:`compile_plan` rejects (``GoalRejectedError`` with the action's code and a reason
naming the step, segment, point and joint) a plan that

- names variables the scene does not have, or joints the controller does not drive
  (``INVALID_JOINTS``);
- holds a value that is not finite, a point outside the position limits, times that
  do not increase, a motion faster than the velocity limits, a motion that does not
  start where the plan is at that point, a reparent of an unknown or moving frame, or
  a contact of an unknown frame (``INVALID_GOAL``);
- starts farther than ``start_tolerance`` from the measured state
  (``START_TOLERANCE_VIOLATED``).

It follows the plan's scene through its reparents (using the plan's own
configuration at each one) to know, for each grasp, where the plan assumes the object
and how the gripper should hold it, and for each release, where the object should
land. A release of an object the plan starts holding (a plan made while the robot held it)
is a release by the gripper that holds it. A gripper whose first use in the plan is a
grasp is opened first when it is not open (an opening motion before the first item).
The motion just before a grasp (in the same step) gets a *grasp approach* task,
the one just before a release a *place approach* task (changes of the contacts in
between do not count): the node fills in their corrections from measured object poses.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from tmkit.control.codes import ResultCode
from tmkit.control.errors import GoalRejectedError
from tmkit.control.grippers import Gripper, GripperSet
from tmkit.control.joints import JointSet
from tmkit.control.motion import Interpolation, Motion, Timing, build_motion
from tmkit.control.plan_input import PlanSpec, ReparentSpec, describe
from tmkit.control.trajectory import trajectory_spec
from tmkit.errors import TmkitError, one_of
from tmkit.plan.model import AllowedContacts
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.scene.transforms import inverse

FloatArray = npt.NDArray[np.float64]


class ApproachKind(enum.Enum):
    GRASP = "grasp"  # towards an object to pick up
    PLACE = "place"  # carrying an object to where it is released


@dataclass(frozen=True, eq=False)
class Approach:
    """The workspace task of a motion ending at a grasp or a release by ``gripper``
    of ``frame``: ``T_world_object`` where the plan assumes the object at the grasp,
    ``T_ee_object`` how the plan holds it (in the end effector's frame)."""

    kind: ApproachKind
    gripper: int
    frame: str
    T_world_object: FloatArray
    T_ee_object: FloatArray


@dataclass(frozen=True, eq=False)
class MotionItem:
    step: int
    segment: int
    action: str
    motion: Motion
    arm: int  # the gripper (and QP) whose joints the motion moves most
    approach: Approach | None = None


class ReparentKind(enum.Enum):
    GRASP = "grasp"
    RELEASE = "release"
    PLAIN = "plain"  # no gripper involved


@dataclass(frozen=True, eq=False)
class ReparentItem:
    """A reparent; for a grasp or release, the gripper, its finger motion, and the plan's
    expectation: ``T_ee_object`` after a grasp, ``T_world_object`` after a release."""

    step: int
    segment: int
    action: str
    frame: str
    new_parent: str
    kind: ReparentKind
    gripper: int | None = None
    finger_motion: Motion | None = None
    T_ee_object: FloatArray | None = None
    T_world_object: FloatArray | None = None


@dataclass(frozen=True)
class ContactsItem:
    """A change of the contacts the scene allows, for the live scene."""

    step: int
    segment: int
    action: str
    change: AllowedContacts


Item = MotionItem | ReparentItem | ContactsItem


def last_motion(items: Sequence[Item], before: int) -> int | None:
    """The index of the item before ``before`` that is not a change of contacts, when it
    is a motion (``None`` otherwise)."""
    k = before - 1
    while k >= 0 and isinstance(items[k], ContactsItem):
        k -= 1
    return k if k >= 0 and isinstance(items[k], MotionItem) else None


@dataclass(frozen=True, eq=False)
class Program:
    items: tuple[Item, ...]
    step_count: int
    actions: tuple[str, ...]
    final: FloatArray  # the joint-set configuration the plan ends at


#: Fingers this fraction of their travel from open count as open.
OPEN_TOLERANCE = 0.05


@dataclass(frozen=True)
class CompileSettings:
    start_tolerance: float = 0.05  # rad or m
    timing: Timing = field(default_factory=Timing)


def compile_plan(
    plan: PlanSpec,
    joints: JointSet,
    graph: SceneGraph,
    grippers: GripperSet,
    measured: FloatArray,
    settings: CompileSettings | None = None,
) -> Program:
    """The :class:`Program` of ``plan`` (see the module docstring)."""
    settings = settings or CompileSettings()
    program = _compile(plan, joints, graph, grippers, measured, settings, ())
    opened = _to_open(program, plan, joints, grippers, measured)
    if not opened:
        return program
    return _compile(plan, joints, graph, grippers, measured, settings, opened)


def _to_open(
    program: Program,
    plan: PlanSpec,
    joints: JointSet,
    grippers: GripperSet,
    measured: FloatArray,
) -> tuple[int, ...]:
    """The grippers to open before the plan: those whose first use in it is a grasp
    (which expects an open, empty hand) whose fingers are not open, and whose fingers
    no motion of the plan moves (a stop between closing on an object and the scene's
    reparent leaves the hand closed on what the scene says is free)."""
    moved = {
        int(k)
        for item in program.items
        if isinstance(item, MotionItem)
        for k in item.motion.indices
    }
    start = dict(zip(plan.variables, plan.start, strict=True))
    first: dict[int, ReparentKind] = {}
    for item in program.items:
        if isinstance(item, ReparentItem) and item.gripper is not None:
            first.setdefault(item.gripper, item.kind)
    opened = []
    for k, kind in sorted(first.items()):
        gripper = grippers[k]
        finger = joints.index_of(gripper.joint)
        position = start.get(gripper.joint, float(measured[finger]))
        if (
            kind is ReparentKind.GRASP
            and finger not in moved
            and abs(position - gripper.open_position) > OPEN_TOLERANCE * gripper.travel
        ):
            opened.append(k)
    return tuple(opened)


def _compile(
    plan: PlanSpec,
    joints: JointSet,
    graph: SceneGraph,
    grippers: GripperSet,
    measured: FloatArray,
    settings: CompileSettings,
    opened: tuple[int, ...],
) -> Program:
    tolerance = settings.start_tolerance
    config = np.array(measured, dtype=np.float64)
    _check_start(plan, joints, graph, config, tolerance)
    for name, value in zip(plan.variables, plan.start, strict=True):
        if name in joints:
            config[joints.index_of(name)] = value
    table = graph.variables
    scene_indices = np.array([joints.index_of(n) if n in joints else -1 for n in table.names])
    defaults = table.default().vector

    def scene_config() -> Configuration:
        vector = np.where(scene_indices >= 0, config[np.maximum(scene_indices, 0)], defaults)
        return table.configuration(vector)

    arm_indices = [
        {int(x) for x in joints.indices(_arm_variables(graph, joints, g.end_effector))}
        for g in grippers.grippers
    ]
    items: list[Item] = []
    first_action = plan.steps[0].action if plan.steps else ""
    for k in opened:
        gripper = grippers[k]
        what = f"opening the {gripper.end_effector} gripper before the plan"
        motion = _finger_motion(gripper, joints, config, gripper.open_position, what)
        config[motion.indices] = motion.end
        items.append(MotionItem(0, 0, first_action, motion, k))
    held: dict[str, tuple[int, FloatArray]] = {}
    for i, step in enumerate(plan.steps):
        for j, segment in enumerate(step.segments):
            what = describe(i, step.action, j)
            if isinstance(segment, AllowedContacts):
                for name in sorted({n for pair in segment.allow + segment.end for n in pair}):
                    if name not in graph:
                        raise GoalRejectedError(
                            f"{what}: a contact of unknown frame '{name}'",
                            expected=one_of(graph.names()),
                        )
                items.append(ContactsItem(i, j, step.action, segment))
                continue
            if isinstance(segment, ReparentSpec):
                item, graph = _reparent(
                    i,
                    j,
                    step.action,
                    segment,
                    graph,
                    grippers,
                    joints,
                    config,
                    held,
                    scene_config(),
                    what,
                )
                before = last_motion(items, len(items))
                approach = _approach(item)
                if approach is not None and before is not None:
                    previous = items[before]
                    if isinstance(previous, MotionItem) and previous.step == i:
                        items[before] = replace(previous, approach=approach)
                if item.finger_motion is not None:
                    config[item.finger_motion.indices] = item.finger_motion.end
                items.append(item)
                continue
            motion = build_motion(
                segment,
                joints,
                interpolation=Interpolation.QUINTIC,
                timing=settings.timing,
                what=what,
            )
            gap = np.abs(motion.start - config[motion.indices])
            if np.any(gap > tolerance):
                k = int(np.argmax(gap))
                raise GoalRejectedError(
                    f"{what} starts with joint {joints.names[motion.indices[k]]} at "
                    f"{motion.start[k]:.6g}, {gap[k]:.3g} from where the plan is then "
                    f"({config[motion.indices[k]]:.6g})",
                    expected=f"a start within {tolerance} of the previous segment's end",
                )
            config[motion.indices] = motion.end
            moved = set(int(x) for x in motion.indices)
            overlap = [len(moved & arm) for arm in arm_indices]
            arm = int(np.argmax(overlap)) if overlap else 0
            items.append(MotionItem(i, j, step.action, motion, arm))
    return Program(
        items=tuple(items),
        step_count=len(plan.steps),
        actions=tuple(step.action for step in plan.steps),
        final=config,
    )


def _arm_variables(graph: SceneGraph, joints: JointSet, tip: str) -> list[str]:
    names = []
    for name in graph.chain(graph.root, tip):
        joint = graph[name].joint
        if joint is not None and joint.variable in joints and joint.variable not in names:
            names.append(joint.variable)
    return names


def _check_start(
    plan: PlanSpec, joints: JointSet, graph: SceneGraph, measured: FloatArray, tolerance: float
) -> None:
    unknown = [v for v in plan.variables if v not in graph.variables]
    if unknown:
        raise GoalRejectedError(
            f"the plan's start names variable(s) the scene does not have: {', '.join(unknown)}",
            ResultCode.INVALID_JOINTS,
            expected=one_of(graph.variables.names),
        )
    for name, value in zip(plan.variables, plan.start, strict=True):
        if name not in joints:
            continue
        k = joints.index_of(name)
        if not joints.lower[k] - 1e-9 <= value <= joints.upper[k] + 1e-9:
            raise GoalRejectedError(
                f"the plan's start value of {name}, {value:.6g}, is outside its limits "
                f"[{joints.lower[k]:.6g}, {joints.upper[k]:.6g}]"
            )
        if abs(value - measured[k]) > tolerance:
            raise GoalRejectedError(
                f"the robot is not at the plan's start: joint {name} is at "
                f"{measured[k]:.6g}, the plan starts at {value:.6g} "
                f"({abs(value - measured[k]):.3g} apart)",
                ResultCode.START_TOLERANCE_VIOLATED,
                expected=f"every joint within start_tolerance {tolerance}",
            )


def _reparent(
    step: int,
    segment: int,
    action: str,
    spec: ReparentSpec,
    graph: SceneGraph,
    grippers: GripperSet,
    joints: JointSet,
    config: FloatArray,
    held: dict[str, tuple[int, FloatArray]],
    q: Configuration,
    what: str,
) -> tuple[ReparentItem, SceneGraph]:
    new_parent = spec.new_parent or graph.root
    for role, name in (("frame", spec.frame), ("new parent", new_parent)):
        if name != graph.root and name not in graph:
            raise GoalRejectedError(
                f"{what}: reparent of unknown {role} '{name}'", expected=one_of(graph.names())
            )
    try:
        moved = graph.reparent(spec.frame, new_parent, q)
    except TmkitError as error:
        raise GoalRejectedError(f"{what}: {error.message}", expected=error.expected) from error
    grasp_by = grippers.carrying(graph, new_parent)
    if spec.frame not in held:
        # an object the plan starts holding (made while the robot held it)
        carried = grippers.carrying(graph, spec.frame)
        if carried is not None and carried != grasp_by:
            held[spec.frame] = (carried, _T_ee(graph, grippers[carried], spec.frame, q))
    release_by = held[spec.frame][0] if spec.frame in held else None
    if grasp_by is not None and release_by is None:
        gripper = grippers[grasp_by]
        T_world_object = graph.T_world(spec.frame, q)
        T_ee_object = _T_ee(graph, gripper, spec.frame, q)
        held[spec.frame] = (grasp_by, T_ee_object)
        item = ReparentItem(
            step,
            segment,
            action,
            spec.frame,
            new_parent,
            ReparentKind.GRASP,
            grasp_by,
            _finger_motion(gripper, joints, config, gripper.closed_position, what),
            T_ee_object=T_ee_object,
            T_world_object=T_world_object,
        )
    elif release_by is not None and grasp_by != release_by:
        gripper = grippers[release_by]
        item = ReparentItem(
            step,
            segment,
            action,
            spec.frame,
            new_parent,
            ReparentKind.RELEASE,
            release_by,
            _finger_motion(gripper, joints, config, gripper.open_position, what),
            T_ee_object=held[spec.frame][1],
            T_world_object=graph.T_world(spec.frame, q),
        )
        del held[spec.frame]
    else:
        item = ReparentItem(step, segment, action, spec.frame, new_parent, ReparentKind.PLAIN)
    return item, moved


def _T_ee(graph: SceneGraph, gripper: Gripper, frame: str, q: Configuration) -> FloatArray:
    """``T_ee_frame``: ``frame`` in ``gripper``'s end-effector frame at ``q``."""
    return inverse(graph.T_world(gripper.end_effector, q)) @ graph.T_world(frame, q)


def _approach(item: ReparentItem) -> Approach | None:
    """The task of the motion before a grasp or release (``None`` for a plain one)."""
    if item.gripper is None or item.T_ee_object is None or item.T_world_object is None:
        return None
    kind = ApproachKind.GRASP if item.kind is ReparentKind.GRASP else ApproachKind.PLACE
    return Approach(kind, item.gripper, item.frame, item.T_world_object, item.T_ee_object)


def _finger_motion(
    gripper: Gripper, joints: JointSet, config: FloatArray, target: float, what: str
) -> Motion:
    """Fingers from where the plan has them to ``target``, rest to rest at ``speed``."""
    k = joints.index_of(gripper.joint)
    start = float(config[k])
    duration = max(0.05, 15.0 / 8.0 * abs(target - start) / gripper.speed)
    spec = trajectory_spec(
        (gripper.joint,), [[start], [target]], times=[0.0, duration], what=f"{what} (fingers)"
    )
    return build_motion(spec, joints, interpolation=Interpolation.QUINTIC, what=what)
