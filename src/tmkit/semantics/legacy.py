"""``tmsmtpy`` and ``aminopy``: the modules the original TMKit's semantics scripts import.

The original ran Python 2 scripts that ``import tmsmtpy as tm`` and ``import aminopy as
aa`` and register their functions with ``tm.bind_*``. :class:`LegacyRuntime` makes a
fresh pair of module objects for one script (so nothing is shared between scripts and
``sys.modules`` is never touched: the loader resolves the two names for that script
only) and turns what the script registered into a
:class:`~tmkit.semantics.registry.DomainSemantics`.

Conventions kept from the original: scenes are :class:`~tmkit.semantics.legacy_views.SceneView`
(``scene[name]``, ``NameError`` when missing); an operator is a list whose first element
is its name and whose other elements are its arguments with mangled names split into
their parts, integers as ``int`` (``["PUT-DOWN", "block_a", "front_table", 0, -1]``, as
plan files show it); transforms are 4×4 arrays; plans have ``initial_scene``,
``initial_config``, ``final_scene`` and ``final_config``. Motion goals of ``op_motion`` and
``op_cartesian`` are full poses of the chain's tip.
"""

from __future__ import annotations

import threading
import types
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from tmkit.motion import Orientation, PoseGoal
from tmkit.scene.config import Configuration
from tmkit.scene.geometry import Box
from tmkit.scene.graph import SceneGraph
from tmkit.scene.transforms import from_rotation_translation, quaternion_to_matrix
from tmkit.semantics import builders
from tmkit.semantics.context import RefinementContext
from tmkit.semantics.errors import SemanticsError
from tmkit.semantics.fragment import Fragment
from tmkit.semantics.legacy_views import (
    ChainView,
    FrameView,
    SceneView,
    frame_of,
    graph_of,
    shape_of,
)
from tmkit.semantics.names import mangle, unmangle
from tmkit.semantics.registry import DomainSemantics, OperatorCall, Semantics


class LegacyPlan:
    """A plan fragment as the original scripts see it."""

    def __init__(self, fragment: Fragment) -> None:
        self.fragment = fragment

    @property
    def initial_scene(self) -> SceneView:
        return SceneView(self.fragment.initial_scene)

    @property
    def final_scene(self) -> SceneView:
        return SceneView(self.fragment.final_scene)

    @property
    def initial_config(self) -> Configuration:
        return self.fragment.initial_config

    @property
    def final_config(self) -> Configuration:
        return self.fragment.final_config

    def __repr__(self) -> str:
        return f"<plan of {len(self.fragment.records)} segments>"


def _fragment(plan: object, what: str) -> Fragment:
    if isinstance(plan, LegacyPlan):
        return plan.fragment
    if isinstance(plan, Fragment):
        return plan
    raise SemanticsError(f"{what}: expected a plan (from tm.op_nop, tm.op_motion, ...)")


def _transform(value: object, what: str) -> np.ndarray:
    T = np.asarray(value, dtype=np.float64)
    if T.shape != (4, 4):
        raise SemanticsError(f"{what}: expected a transform (aa.tf2, aa.mul), got {T.shape}")
    return T


def legacy_op(op: OperatorCall) -> list[Any]:
    """An operator as the original scripts receive it (names split, integers as int)."""
    out: list[Any] = [op.name]
    for arg in op.args:
        out.extend(unmangle(arg))
    return out


class LegacyRuntime:
    """The ``tmsmtpy`` / ``aminopy`` pair of one script, and what it registered."""

    def __init__(self, origin: str) -> None:
        self.origin = origin
        self.registry = Semantics()
        self._local = threading.local()
        self.tmsmtpy = self._tmsmtpy()
        self.aminopy = self._aminopy()

    @property
    def context(self) -> RefinementContext | None:
        return getattr(self._local, "context", None)

    # ------------------------------------------------------------------ tmsmtpy
    def _tmsmtpy(self) -> types.ModuleType:
        module = types.ModuleType("tmsmtpy", "TMKit's task-motion bindings (compatibility)")
        registry = self.registry

        def bind_scene_state(function: Callable[..., Any]) -> None:
            registry.scene_state_fn = lambda scene, config: function(SceneView(scene), config)

        def bind_goal_state(function: Callable[..., Any]) -> None:
            registry.goal_state_fn = lambda scene, config: function(SceneView(scene), config)

        def bind_scene_objects(function: Callable[..., Any]) -> None:
            registry.objects_fn = lambda scene: function(SceneView(scene))

        def bind_collision_constraint(function: Callable[..., Any]) -> None:
            def constraint(scene: SceneGraph, op: OperatorCall, frames: tuple[str, ...]) -> Any:
                return function(SceneView(scene), legacy_op(op), list(frames))

            registry.collision_fn = constraint

        def bind_refine_operator(function: Callable[..., Any], name: str) -> None:
            def refine(scene: SceneGraph, config: Configuration, op: OperatorCall) -> Fragment:
                before = self.context
                self._local.context = op.context
                try:
                    plan = function(SceneView(scene), config, legacy_op(op))
                finally:
                    self._local.context = before
                return _fragment(plan, f"the refinement of {name}")

            registry.refiners[str(name).lower()] = refine

        def op_nop(scene: object, config: Configuration) -> LegacyPlan:
            return LegacyPlan(Fragment.at(graph_of(scene), config, self.context))

        def op_motion(prev: object, chain: ChainView, goal: object) -> LegacyPlan:
            fragment = _fragment(prev, "op_motion")
            arm = builders.Arm(chain.root, chain.tip)
            target = PoseGoal(_transform(goal, "op_motion"), Orientation.FULL)
            return LegacyPlan(builders.motion_to_pose(fragment, arm, target))

        def op_cartesian(prev: object, chain: ChainView, goal: object) -> LegacyPlan:
            fragment = _fragment(prev, "op_cartesian")
            arm = builders.Arm(chain.root, chain.tip)
            return LegacyPlan(builders.cartesian(fragment, arm, _transform(goal, "op_cartesian")))

        def op_reparent(prev: object, new_parent: str, frame: str) -> LegacyPlan:
            return LegacyPlan(builders.reparent(_fragment(prev, "op_reparent"), frame, new_parent))

        def op_tf_abs(prev: object, frame: str) -> np.ndarray:
            fragment = _fragment(prev, "op_tf_abs")
            return _pose(fragment, lambda s, q: s.T_world(s.require(frame), q), "op_tf_abs")

        def op_tf_rel(prev: object, parent: str, child: str) -> np.ndarray:
            fragment = _fragment(prev, "op_tf_rel")
            return _pose(
                fragment, lambda s, q: s.T_relative(parent, s.require(child), q), "op_tf_rel"
            )

        def op_scene(prev: object) -> SceneView:
            return SceneView(_fragment(prev, "op_scene").final_scene)

        def op_config(prev: object) -> Configuration:
            return _fragment(prev, "op_config").final_config

        def collect_frame_type(scene: object, type_name: str) -> list[FrameView]:
            return [FrameView(f) for f in graph_of(scene).frames_of_type(type_name)]

        for function in (
            bind_scene_state, bind_goal_state, bind_scene_objects, bind_collision_constraint,
            bind_refine_operator, op_nop, op_motion, op_cartesian, op_reparent, op_tf_abs,
            op_tf_rel, op_scene, op_config, collect_frame_type,
        ):  # fmt: skip
            setattr(module, function.__name__, function)
        setattr(module, "mangle", mangle)  # noqa: B010 (a module made at run time)
        setattr(module, "unmangle", lambda name: list(unmangle(name)))  # noqa: B010
        return module

    # ------------------------------------------------------------------ aminopy
    def _aminopy(self) -> types.ModuleType:
        module = types.ModuleType("aminopy", "Amino scene and transform bindings (compatibility)")

        def scene_chain(scene: object, root: str, tip: str) -> ChainView:
            graph = graph_of(scene)
            if root and root != graph.root and root not in graph:
                raise NameError(f"no frame named '{root}' in the scene")
            if tip not in graph:
                raise NameError(f"no frame named '{tip}' in the scene")
            return ChainView(graph, root, tip)

        def frame_isa(frame: object, type_name: str) -> bool:
            return frame_of(frame).isa(type_name)

        def shape_is_box(shape: object) -> bool:
            return isinstance(shape_of(shape), Box)

        def tf2(rotation: object, translation: Sequence[float]) -> np.ndarray:
            return from_rotation_translation(_rotation(rotation), [float(v) for v in translation])

        def mul(*transforms: object) -> np.ndarray:
            result = np.eye(4)
            for T in transforms:
                result = result @ _transform(T, "mul")
            return result

        def translation(T: object) -> list[float]:
            return [float(v) for v in _transform(T, "translation")[:3, 3]]

        def frame_fixed_tf(frame: object) -> np.ndarray:
            return np.array(frame_of(frame).T_parent_frame)

        def tf_inverse(T: object) -> np.ndarray:
            from tmkit.scene.transforms import inverse

            return np.array(inverse(_transform(T, "tf_inverse")))

        for function in (
            scene_chain, frame_isa, shape_is_box, tf2, mul, translation, frame_fixed_tf,
            tf_inverse,
        ):  # fmt: skip
            setattr(module, function.__name__, function)
        return module

    # ------------------------------------------------------------------ result
    def semantics(self) -> DomainSemantics | None:
        """What the script registered (``None`` when it registered nothing)."""
        registry = self.registry
        if registry.scene_state_fn is None and not registry.refiners:
            return None
        frozen = registry.freeze(self.origin)
        return DomainSemantics(
            origin=frozen.origin,
            scene_state_fn=frozen.scene_state_fn,
            refiners=frozen.refiners,
            goal_state_fn=frozen.goal_state_fn,
            objects_fn=frozen.objects_fn,
            collision_fn=frozen.collision_fn,
            style="tmsmtpy",
        )


def _pose(
    fragment: Fragment,
    query: Callable[[SceneGraph, Configuration], np.ndarray],
    what: str,
) -> np.ndarray:
    from tmkit.errors import TmkitError

    try:
        return np.array(query(fragment.final_scene, fragment.final_config))
    except TmkitError as error:
        raise NameError(f"{what}: {error.message}") from None


def _rotation(value: object) -> np.ndarray:
    """A rotation as the original gave it: ``1`` (identity), a quaternion (x, y, z, w) or
    a 3×3 matrix."""
    if isinstance(value, int | float) and value == 1:
        return np.eye(3)
    array = np.asarray(value, dtype=np.float64)
    if array.shape == (4,):
        return np.asarray(quaternion_to_matrix(tuple(float(v) for v in array)))
    if array.shape == (3, 3):
        return array
    raise SemanticsError(
        f"tf2: cannot read a rotation from {value!r}",
        expected="1 (identity), a quaternion [x, y, z, w] or a 3x3 matrix",
    )
