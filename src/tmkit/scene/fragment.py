"""Scene fragments: frames and allowed pairs that need not be a whole scene yet.

A compiled environment may hang its frames under frames of a robot compiled
separately; on its own it is a :class:`SceneFragment` (its parents may be outside it).
:func:`combine` composes fragments in order into a checked
:class:`~tmkit.scene.graph.SceneGraph`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from tmkit.errors import one_of
from tmkit.scene.errors import SceneError
from tmkit.scene.frame import Frame
from tmkit.scene.graph import DEFAULT_ROOT, SceneGraph, SceneMetadata


@dataclass(frozen=True)
class SceneFragment:
    """Frames (parents before children where both are inside), allowed pairs and
    provenance, read from ``source`` (a file name for messages)."""

    frames: tuple[Frame, ...]
    allowed: tuple[tuple[str, str], ...] = ()
    metadata: SceneMetadata = field(default_factory=SceneMetadata)
    root: str = DEFAULT_ROOT
    source: str = ""

    @classmethod
    def of_graph(cls, graph: SceneGraph, exclude: SceneGraph | None = None) -> SceneFragment:
        """The frames and allowed pairs of ``graph`` that are not in ``exclude``."""
        frames = tuple(f for f in graph.frames() if exclude is None or f.name not in exclude)
        allowed = tuple(
            sorted(
                p
                for p in graph.allowed_collisions
                if exclude is None or p not in exclude.allowed_collisions
            )
        )
        metadata = graph.metadata
        if exclude is not None and metadata.robot_description == exclude.metadata.robot_description:
            metadata = SceneMetadata(sources=metadata.sources)
        return cls(frames, allowed, metadata, graph.root)


def combine(fragments: Sequence[SceneFragment]) -> SceneGraph:
    """The scene graph of ``fragments`` composed in order. Every parent must be in some
    fragment (or be the root); all fragments must share the root's name."""
    if not fragments:
        raise SceneError("no scene fragments to compose", expected="one or more scenes")
    if len(fragments) == 1:  # the common case: the graph's own checks suffice ...
        only = fragments[0]
        try:
            return SceneGraph.from_frames(
                only.frames, root=only.root, allowed=only.allowed, metadata=only.metadata
            )
        except SceneError:
            _check(fragments)  # ... and a failure is explained in terms of the files
            raise
    _check(fragments)
    allowed = [pair for fragment in fragments for pair in fragment.allowed]
    descriptions = [f.metadata.robot_description for f in fragments]
    metadata = SceneMetadata(
        sources=tuple(s for f in fragments for s in f.metadata.sources),
        robot_description=next((d for d in descriptions if d), ""),
        urdf_paths=tuple(p for f in fragments for p in f.metadata.urdf_paths),
    )
    return SceneGraph.from_frames(
        (frame for fragment in fragments for frame in fragment.frames),
        root=fragments[0].root,
        allowed=allowed,
        metadata=metadata,
    )


def _check(fragments: Sequence[SceneFragment]) -> None:
    """Raise for fragments that do not compose: different roots, a frame name used
    twice, a parent that no fragment defines."""
    root = fragments[0].root
    known = {root}
    total = 1
    for fragment in fragments:
        if fragment.root != root:
            raise SceneError(
                f"scene {fragment.source} has root '{fragment.root}', but "
                f"{fragments[0].source} has root '{root}'",
                expected="scenes composed under one root name",
            )
        known.update(frame.name for frame in fragment.frames)
        total += len(fragment.frames)
        if len(known) != total:
            _duplicates(fragments)
    for fragment in fragments:
        for frame in fragment.frames:
            if frame.parent not in known:
                raise SceneError(
                    f"frame '{frame.name}' of {fragment.source} hangs under '{frame.parent}', "
                    "which no scene given defines (compose it after the scene that "
                    "defines its parent)",
                    location=frame.origin,
                    expected=one_of(known),
                )


def _duplicates(fragments: Sequence[SceneFragment]) -> None:
    """Raise for the first frame name defined twice in ``fragments`` (or the root's)."""
    seen: dict[str, str] = {fragments[0].root: "the global root"}
    for fragment in fragments:
        for frame in fragment.frames:
            if frame.name in seen:
                raise SceneError(
                    f"frame '{frame.name}' of {fragment.source} is also in {seen[frame.name]}",
                    location=frame.origin,
                    expected="scenes with distinct frame names",
                )
            seen[frame.name] = fragment.source or "a scene"
