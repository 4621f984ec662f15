"""Registering domain semantics, and the registered semantics as one value.

A semantics file written against this API makes one :class:`Semantics` and registers
its functions on it with decorators (after the seed's Fig. 7b)::

    from tmkit.semantics import Semantics, nop, motion_to_pose, reparent

    semantics = Semantics("blocks on a table")

    @semantics.scene_state          # (scene, config) -> facts
    def state(scene, config): ...

    @semantics.goal_state           # (goal scene, config) -> goal facts
    def goal(scene, config): ...

    @semantics.scene_objects        # scene -> [[TYPE, name...], ...]
    def objects(scene): ...

    @semantics.refine("PICK-UP", "UNSTACK")   # (scene, config, op) -> Fragment
    def pick(scene, config, op): ...

    @semantics.collision_constraint  # (scene, op, colliding frame names) -> facts
    def blocked_by(scene, op, frames): ...

Facts are nested prefix lists as :func:`tmkit.task.problem_from_facts` takes them. The
``op`` a refinement receives is an :class:`OperatorCall`: ``op[0]`` is the action's name,
``op[1:]`` its arguments (task object names, mangled: ``front_table__0__-1``), and
``op.parts(2)`` splits argument 2 into its parts.

The loader (:mod:`tmkit.semantics.loader`) turns the registrations into a
:class:`DomainSemantics`: the functions with the calling conventions made uniform (the
original TMKit's scripts register through ``tmsmtpy`` instead; see
:mod:`tmkit.semantics.legacy`), called through :func:`tmkit.semantics.calls.call`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

from tmkit.errors import one_of
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph
from tmkit.semantics.calls import call
from tmkit.semantics.context import RefinementContext
from tmkit.semantics.errors import SemanticsError
from tmkit.semantics.fragment import Fragment
from tmkit.semantics.names import unmangle

Facts = list[Any]  # nested prefix lists
StateFn = Callable[[SceneGraph, Configuration], Sequence[Any]]
ObjectsFn = Callable[[SceneGraph], Sequence[Any]]
CollisionFn = Callable[[SceneGraph, "OperatorCall", tuple[str, ...]], Sequence[Any] | None]
RefineFn = Callable[[SceneGraph, Configuration, "OperatorCall"], Fragment]
F = TypeVar("F", bound=Callable[..., Any])


@dataclass(frozen=True)
class OperatorCall(Sequence[str]):
    """A ground task operator as a refinement function sees it: a sequence
    ``(NAME, ARG...)``, with the refinement context of the running loop."""

    name: str
    args: tuple[str, ...] = ()
    context: RefinementContext | None = field(default=None, repr=False, compare=False)

    def __getitem__(self, index: Any) -> Any:
        return (self.name, *self.args)[index]

    def __len__(self) -> int:
        return 1 + len(self.args)

    def __iter__(self) -> Iterator[str]:
        return iter((self.name, *self.args))

    def parts(self, index: int) -> tuple[str | int, ...]:
        """Element ``index`` split into its mangled parts (``("front_table", 0, -1)``)."""
        return unmangle(self[index])

    def __str__(self) -> str:
        return " ".join((self.name, *self.args))


class Semantics:
    """Collects the functions of a domain semantics (see the module docstring)."""

    def __init__(self, name: str = "") -> None:
        self.name = name
        self.scene_state_fn: StateFn | None = None
        self.goal_state_fn: StateFn | None = None
        self.objects_fn: ObjectsFn | None = None
        self.collision_fn: CollisionFn | None = None
        self.refiners: dict[str, RefineFn] = {}

    def scene_state(self, function: F) -> F:
        """Register the scene-state function ``(scene, config) -> facts``."""
        self.scene_state_fn = function
        return function

    def goal_state(self, function: F) -> F:
        """Register the goal-state function ``(goal scene, config) -> facts`` (default:
        the scene-state function)."""
        self.goal_state_fn = function
        return function

    def scene_objects(self, function: F) -> F:
        """Register the objects function ``scene -> [[TYPE, name...], ...]``."""
        self.objects_fn = function
        return function

    def collision_constraint(self, function: F) -> F:
        """Register ``(scene, op, colliding frame names) -> facts``: the partial state in
        which a failed operator is forbidden (``None``: no constraint of this kind)."""
        self.collision_fn = function
        return function

    def refine(self, *operators: str) -> Callable[[F], F]:
        """Register a refinement ``(scene, config, op) -> Fragment`` for the operators
        named (case-insensitive)."""
        if not operators:
            raise SemanticsError("refine() needs the name of at least one operator")

        def register(function: F) -> F:
            for name in operators:
                self.refiners[name.lower()] = function
            return function

        return register

    def freeze(self, origin: str) -> DomainSemantics:
        """The registered semantics as a value (``origin``: the file, for messages)."""
        if self.scene_state_fn is None:
            raise SemanticsError(
                f"{origin}: the semantics registers no scene-state function",
                expected="@semantics.scene_state on a function (scene, config) -> facts",
            )
        if not self.refiners:
            raise SemanticsError(
                f"{origin}: the semantics registers no refinement function",
                expected='@semantics.refine("OPERATOR") on a function (scene, config, op)',
            )
        return DomainSemantics(
            origin=origin,
            name=self.name,
            scene_state_fn=self.scene_state_fn,
            goal_state_fn=self.goal_state_fn,
            objects_fn=self.objects_fn,
            refiners=dict(self.refiners),
            collision_fn=self.collision_fn,
        )


@dataclass(frozen=True)
class DomainSemantics:
    """The functions of one semantics file, called with clear errors (see
    :mod:`tmkit.semantics.calls`). ``origin`` is the file they came from."""

    origin: str
    scene_state_fn: StateFn
    refiners: Mapping[str, RefineFn]
    name: str = ""
    goal_state_fn: StateFn | None = None
    objects_fn: ObjectsFn | None = None
    collision_fn: CollisionFn | None = None
    style: str = "tmkit"  # "tmkit" (this API) or "tmsmtpy" (the original's scripts)

    @property
    def operators(self) -> tuple[str, ...]:
        """The operators (lower case) that have a refinement function."""
        return tuple(sorted(self.refiners))

    @property
    def has_collision_constraint(self) -> bool:
        return self.collision_fn is not None

    def scene_state(self, scene: SceneGraph, config: Configuration) -> Facts:
        facts = call(self.origin, "scene_state", self.scene_state_fn, scene, config)
        return _facts(self.origin, "scene_state", facts)

    def goal_state(self, scene: SceneGraph, config: Configuration) -> Facts:
        function = self.goal_state_fn or self.scene_state_fn
        facts = call(self.origin, "goal_state", function, scene, config)
        return _facts(self.origin, "goal_state", facts)

    def objects(self, scene: SceneGraph) -> Facts:
        if self.objects_fn is None:
            return []
        groups = call(self.origin, "scene_objects", self.objects_fn, scene)
        return _facts(self.origin, "scene_objects", groups)

    def refine(self, scene: SceneGraph, config: Configuration, op: OperatorCall) -> Fragment:
        """The fragment refining ``op`` from ``scene`` at ``config``; raises
        :class:`~tmkit.semantics.errors.RefinementError` when it cannot be refined."""
        function = self.refiners.get(op.name.lower())
        if function is None:
            raise SemanticsError(
                f"{self.origin}: no refinement function for operator '{op.name}'",
                expected=one_of(self.refiners),
            )
        role = f"the refinement of {op.name}"
        fragment = call(self.origin, role, function, scene, config, op)
        if not isinstance(fragment, Fragment):
            raise SemanticsError(
                f"{self.origin}: {role} returned {type(fragment).__name__}, not a plan fragment",
                expected="the Fragment of an operator builder (nop, motion_to_pose, reparent...)",
            )
        if fragment.initial_scene is not scene or fragment.initial_config != config:
            raise SemanticsError(
                f"{self.origin}: {role} returned a fragment that does not start at the "
                "operator's start state",
                expected="a fragment built from nop(scene, config, op) of the arguments given",
            )
        return fragment

    def collision_constraint(
        self, scene: SceneGraph, op: OperatorCall, frames: tuple[str, ...]
    ) -> Facts | None:
        """The partial state the collision function gives for a failed ``op`` (``None``
        when there is no such function or it declines)."""
        if self.collision_fn is None:
            return None
        result = call(self.origin, "collision_constraint", self.collision_fn, scene, op, frames)
        return None if result is None else _facts(self.origin, "collision_constraint", result)


def _facts(origin: str, role: str, value: object) -> Facts:
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise SemanticsError(
            f"{origin}: {role} returned {type(value).__name__}, not a list of facts",
            expected="a list of prefix lists such as [['CLEAR', 'block_a'], ...]",
        )
    return list(value)
