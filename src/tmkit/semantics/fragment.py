"""Plan fragments: what refining one operator produces.

A :class:`Fragment` is the refinement of (part of) a task operator: the scene graph and
configuration it starts from, the segments it adds in order — motions and reparents —
and the scene graph and configuration it ends in. Each segment is kept with the scene
and configuration it starts in (:class:`SegmentRecord`), so that the plan can be
re-checked segment by segment. Fragments are values: each operator builder of
:mod:`tmkit.semantics.builders` returns a new one that extends its argument, and scene
graphs are persistent, so keeping every intermediate fragment (the loop caches them per
plan prefix) costs only what changed.

The attribute names ``initial_scene``, ``initial_config``, ``final_scene`` and
``final_config`` are those of the original TMKit's plans.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from tmkit.plan.model import AllowedContacts, MotionSegment, Reparent, Segment
from tmkit.scene.config import Configuration
from tmkit.scene.graph import SceneGraph

if TYPE_CHECKING:
    from tmkit.semantics.context import RefinementContext


@dataclass(frozen=True, eq=False)
class SegmentRecord:
    """A segment and the scene graph and configuration it starts in (for a motion: the
    graph it was planned and checked in, allowed contacts included)."""

    segment: Segment
    scene: SceneGraph
    config: Configuration


@dataclass(frozen=True, eq=False)
class Fragment:
    """A partial plan from ``initial_*`` to ``final_*`` through ``records``.

    ``context`` is the refinement context of the run that made it (``None`` outside a
    planning run: such a fragment can be built and queried, but not extended by motion).
    """

    initial_scene: SceneGraph
    initial_config: Configuration
    final_scene: SceneGraph
    final_config: Configuration
    records: tuple[SegmentRecord, ...] = ()
    context: RefinementContext | None = field(default=None, repr=False)

    @classmethod
    def at(
        cls,
        scene: SceneGraph,
        config: Configuration,
        context: RefinementContext | None = None,
    ) -> Fragment:
        """The empty fragment at a state."""
        return cls(scene, config, scene, config, (), context)

    @property
    def segments(self) -> tuple[Segment, ...]:
        return tuple(r.segment for r in self.records)

    @property
    def motions(self) -> tuple[MotionSegment, ...]:
        return tuple(s for s in self.segments if isinstance(s, MotionSegment))

    @property
    def scene(self) -> SceneGraph:
        """The scene graph at the end (``final_scene``)."""
        return self.final_scene

    @property
    def config(self) -> Configuration:
        """The configuration at the end (``final_config``)."""
        return self.final_config

    def then_motion(self, segment: MotionSegment, final_config: Configuration) -> Fragment:
        """This fragment followed by ``segment`` (planned in ``final_scene``)."""
        record = SegmentRecord(segment, self.final_scene, self.final_config)
        return replace(self, final_config=final_config, records=(*self.records, record))

    def then_reparent(self, reparent: Reparent, final_scene: SceneGraph) -> Fragment:
        """This fragment followed by a reparent that gives ``final_scene``."""
        record = SegmentRecord(reparent, self.final_scene, self.final_config)
        return replace(self, final_scene=final_scene, records=(*self.records, record))

    def then_contacts(self, change: AllowedContacts) -> Fragment:
        """This fragment followed by a change of the allowed contacts (kept as a segment,
        so that execution tells the live scene; merged into a change right before it)."""
        if change.empty:
            return self
        scene = self.final_scene.with_allowed_collisions(
            change.applied_to(self.final_scene.allowed_collisions)
        )
        records = self.records
        record = SegmentRecord(change, self.final_scene, self.final_config)
        last = records[-1] if records else None
        if last is not None and isinstance(last.segment, AllowedContacts):
            records = records[:-1]
            merged = last.segment.then(change)
            record = SegmentRecord(merged, last.scene, last.config)
            if merged.empty:
                return replace(self, final_scene=scene, records=records)
        return replace(self, final_scene=scene, records=(*records, record))

    def with_scene(self, final_scene: SceneGraph) -> Fragment:
        """This fragment ending in ``final_scene`` instead (a change that is not a plan
        segment, such as contacts allowed for a grasp)."""
        return replace(self, final_scene=final_scene)

    def joined(self, other: Fragment) -> Fragment:
        """This fragment followed by ``other`` (which starts where this one ends)."""
        return replace(
            self,
            final_scene=other.final_scene,
            final_config=other.final_config,
            records=self.records + other.records,
        )
