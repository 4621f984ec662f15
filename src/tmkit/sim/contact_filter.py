"""Letting go: no contact between a released object and the hand that held it until the
hand has moved clear of it.

A grasp is a weld; the fingers close on the object and stay in contact while it is
held. When the weld is switched off, the fingers are still around the object, and a
hand whose fingertips cannot open wider than the object (the Baxter's narrow fingertips
open to 4.8 cm; the demo blocks are 5 cm) would pinch it and drag it along as the hand
leaves. Robot grippers let go by opening; in simulation the same is had by ignoring the
contacts between the released object and the hand's links (the link it was welded to
and every link below it, the fingers) until every pair of their geometries is more than
``clearance`` apart, then restoring them. Objects and hands keep colliding with
everything else meanwhile.

This works on MuJoCo's contact bitmasks, which may change while simulating: two geoms
touch when ``contype₁ & conaffinity₂`` or ``contype₂ & conaffinity₁`` is non-zero. All
colliding geoms normally have both masks 1. While object *i* separates from hand *H*:
the object's geoms have contype ``bit_i`` and conaffinity "all but the hand bit"; the
hand's geoms have contype "the hand bit" and conaffinity "all but ``bit_i``". So *i* and
*H* ignore each other and touch everything else (other objects, other hands, the
table). Each object has its own bit (up to 28 objects; others are released without
this grace).
"""

from __future__ import annotations

from typing import Any

import numpy as np

HAND_BIT = 1 << 1
FIRST_OBJECT_BIT = 3
MAX_OBJECTS = 31 - FIRST_OBJECT_BIT
ALL = (1 << 31) - 1


class ReleaseFilter:
    """Contact exclusion between released objects and their hands (see the module
    docstring), on the model ``m`` of one simulation."""

    def __init__(self, m: Any, object_bodies: dict[str, int], clearance: float = 0.002) -> None:
        self.m = m
        self.clearance = clearance
        colliding = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        self._object_geoms = {
            name: np.flatnonzero((m.geom_bodyid == body) & colliding)
            for name, body in object_bodies.items()
        }
        self._bits = {
            name: 1 << (FIRST_OBJECT_BIT + i)
            for i, name in enumerate(object_bodies)
            if i < MAX_OBJECTS
        }
        self._colliding = colliding
        self._separating: dict[str, int] = {}  # object -> hand body
        self._hand_geoms: dict[int, np.ndarray] = {}

    @property
    def active(self) -> bool:
        """Whether any object is separating from a hand."""
        return bool(self._separating)

    @property
    def separating(self) -> dict[str, int]:
        """Objects still separating from a hand (object → hand body id)."""
        return dict(self._separating)

    def hand_geoms(self, hand: int) -> np.ndarray:
        """Colliding geoms of body ``hand`` and every body below it."""
        found = self._hand_geoms.get(hand)
        if found is None:
            m = self.m
            below = {hand}
            for body in range(hand + 1, m.nbody):  # bodies come parents first
                if int(m.body_parentid[body]) in below:
                    below.add(body)
            found = np.flatnonzero(np.isin(m.geom_bodyid, sorted(below)) & self._colliding)
            self._hand_geoms[hand] = found
        return found

    def release(self, name: str, hand: int) -> bool:
        """Start ignoring contacts of ``name`` with ``hand``; whether it could."""
        if name not in self._bits:
            return False
        self.restore(name)
        self._separating[name] = hand
        self._write()
        return True

    def restore(self, name: str) -> None:
        """Contacts of ``name`` as normal again."""
        if self._separating.pop(name, None) is not None:
            self._write()

    def clear(self) -> None:
        self._separating.clear()
        self._write()

    def update(self, d: Any) -> list[str]:
        """Restore the objects now clear of their hands (geometry from ``d``'s last
        kinematics); the names restored."""
        import mujoco

        done = []
        for name, hand in self._separating.items():
            clear = True
            for g1 in self._object_geoms[name]:
                for g2 in self.hand_geoms(hand):
                    distance = mujoco.mj_geomDistance(
                        self.m, d, int(g1), int(g2), self.clearance, None
                    )
                    if distance < self.clearance:
                        clear = False
                        break
                if not clear:
                    break
            if clear:
                done.append(name)
        for name in done:
            self._separating.pop(name)
        if done:
            self._write()
        return done

    def _write(self) -> None:
        m = self.m
        contype = np.where(self._colliding, 1, 0).astype(m.geom_contype.dtype)
        conaffinity = contype.copy()
        excluded = np.zeros(m.ngeom, dtype=np.int64)  # per geom: objects it ignores
        for name, hand in self._separating.items():
            bit = self._bits[name]
            contype[self._object_geoms[name]] = bit
            conaffinity[self._object_geoms[name]] = ALL & ~HAND_BIT
            excluded[self.hand_geoms(hand)] |= bit  # a geom may be in several hands
        hands = excluded != 0
        contype[hands] = HAND_BIT
        conaffinity[hands] = ALL & ~excluded[hands]
        m.geom_contype[:] = contype
        m.geom_conaffinity[:] = conaffinity
