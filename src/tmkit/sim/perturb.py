"""Perturbation on purpose: objects start away from where the scene believes them.

The controller's correction layer is exercised by a world that differs from the plan's
model. An offset moves an object's start pose by ``(dx, dy, dz)`` m along the root
frame's axes and, optionally, turns it by ``(roll, pitch, yaw)`` rad about its own axes:
``T' = Trans(d) · T · Rot(rpy)``. A random offset (uniform in ±``random_offset`` m in x
and y, from a seeded generator, in object order) comes on top, so a run is repeatable
by its seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from tmkit.errors import one_of
from tmkit.scene.transforms import Transform, frozen, rpy_to_matrix
from tmkit.sim.errors import SimError
from tmkit.sim.layout import BodyKind, ModelLayout


def offset_transform(T_root_object: Transform, offset: Sequence[float]) -> Transform:
    """``T_root_object`` moved by ``offset`` (3 numbers, m; or 6, + rpy rad)."""
    T = np.array(T_root_object, dtype=np.float64)
    if len(offset) == 6:
        T[:3, :3] = T[:3, :3] @ rpy_to_matrix(offset[3:6])
    T[:3, 3] += np.asarray(offset[:3], dtype=np.float64)
    return T


def perturb(
    layout: ModelLayout,
    offsets: Sequence[tuple[str, Sequence[float]]],
    random_offset: float = 0.0,
    seed: int = 0,
) -> ModelLayout:
    """``layout`` with its objects' start poses offset (see the module docstring).
    An offset naming no object of the scene is a :class:`SimError` listing them."""
    given = dict(offsets)
    for name in given:
        if name not in layout.objects:
            raise SimError(
                f"object_offsets names '{name}', which is not a movable object of the scene",
                expected=one_of(layout.objects),
            )
    if not given and random_offset == 0.0:
        return layout
    rng = np.random.default_rng(seed)
    bodies = []
    for body in layout.bodies:
        if body.kind != BodyKind.OBJECT:
            bodies.append(body)
            continue
        T = np.array(body.T_parent_body)
        if body.name in given:
            T = offset_transform(T, given[body.name])
        if random_offset > 0.0:
            dx, dy = rng.uniform(-random_offset, random_offset, size=2)
            T[0, 3] += dx
            T[1, 3] += dy
        bodies.append(replace(body, T_parent_body=frozen(T)))
    return replace(layout, bodies=tuple(bodies))
