"""The scene node's persisted state: the scene revision, the frames moved since load and
the changes of the allowed contacts.

The scene node holds a loaded scene and changes it only by reparenting fixed frames
(grasps, releases), by changing the allowed contacts (a grasp's finger contacts, as the
plan being executed says) and by resets. :func:`scene_state` reduces the current graph
to what differs from the loaded one: each fixed frame whose parent or ``T_parent_frame``
changed, in the current graph's order (parents first), and the allowed pairs added and
removed. :func:`restore_scene` applies such a state to a freshly loaded graph; in that
order no intermediate graph can have a cycle (a frame's new parent and all its
ancestors are already at their final place).

A state file is JSON, written atomically (a temporary file in the same directory,
fsync, ``os.replace``), so a node killed at any instant leaves either the previous
state or the new one, never half of either::

    {"format": "tmkit-scene-state", "version": 1, "revision": 7,
     "sources": ["config/scenes/baxter/baxter-blocks.robray"], "session": "...",
     "moved": [{"frame": "block_a", "parent": "end_effector_grasp",
                "T_parent_frame": [16 numbers, row-major, m]}],
     "allowed": [["block_a", "r_gripper_l_finger_tip"]], "ended": []}

(``allowed`` and ``ended`` may be missing: none.)

``sources`` are the scene files the state belongs to and ``session`` the launch it was
written in: a node loads a state only for the same sources and the same session (a new
launch starts from the loaded scene). Every problem is a :class:`SceneError` naming the
file (and line and column for malformed JSON) and what was expected.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tmkit.errors import SourceLocation, location_in_text, one_of
from tmkit.scene.atomic import write_atomically
from tmkit.scene.errors import SceneError
from tmkit.scene.graph import SceneGraph

FORMAT = "tmkit-scene-state"
VERSION = 1


@dataclass(frozen=True)
class MovedFrame:
    """A fixed frame under ``parent`` at ``T_parent_frame`` (16 floats, row-major, m)."""

    frame: str
    parent: str
    T_parent_frame: tuple[float, ...]


@dataclass(frozen=True)
class SceneState:
    """What the scene node must keep across a restart (see the module docstring)."""

    revision: int
    sources: tuple[str, ...]
    session: str
    moved: tuple[MovedFrame, ...] = ()
    allowed: tuple[tuple[str, str], ...] = ()  # pairs allowed beyond the loaded scene's
    ended: tuple[tuple[str, str], ...] = ()  # pairs of the loaded scene no longer allowed


def scene_state(
    loaded: SceneGraph, current: SceneGraph, revision: int, sources: Sequence[str], session: str
) -> SceneState:
    """The state of ``current`` (derived from ``loaded`` by reparents) at ``revision``."""
    moved = []
    for name in current.order:
        frame, before = current[name], loaded[name]
        if frame.joint is not None:
            continue
        if frame.parent != before.parent or not np.array_equal(
            frame.T_parent_frame, before.T_parent_frame
        ):
            values = tuple(float(v) for v in np.asarray(frame.T_parent_frame).ravel())
            moved.append(MovedFrame(name, frame.parent, values))
    allowed = tuple(sorted(current.allowed_collisions - loaded.allowed_collisions))
    ended = tuple(sorted(loaded.allowed_collisions - current.allowed_collisions))
    return SceneState(revision, tuple(sources), session, tuple(moved), allowed, ended)


def restore_scene(loaded: SceneGraph, state: SceneState, origin: str = "the state") -> SceneGraph:
    """``loaded`` with the frames of ``state`` moved back where they were."""
    graph = loaded
    for moved in state.moved:
        if moved.frame not in graph:
            raise SceneError(
                f"{origin} moves frame '{moved.frame}', which the scene does not have",
                expected=one_of(graph.order),
            )
        frame = graph[moved.frame]
        if frame.joint is not None:
            raise SceneError(
                f"{origin} moves frame '{moved.frame}', which is a joint",
                expected="only fixed frames",
            )
        graph.require(moved.parent, f"parent of '{moved.frame}' in {origin}")
        T = np.array(moved.T_parent_frame, dtype=np.float64).reshape(4, 4)
        graph = graph.replace(frame.moved(moved.parent, T))
    for a, b in state.allowed:
        for name in (a, b):
            graph.require(name, f"frame of an allowed contact in {origin}")
    return graph.with_allowed_collisions(
        (graph.allowed_collisions | set(state.allowed)) - set(state.ended)
    )


def write_state(path: str | Path, state: SceneState) -> None:
    """Write ``state`` to ``path`` atomically (SceneError when it cannot be written)."""
    target = Path(path)
    document = {
        "format": FORMAT,
        "version": VERSION,
        "revision": state.revision,
        "sources": list(state.sources),
        "session": state.session,
        "moved": [
            {"frame": m.frame, "parent": m.parent, "T_parent_frame": list(m.T_parent_frame)}
            for m in state.moved
        ],
        "allowed": [list(pair) for pair in state.allowed],
        "ended": [list(pair) for pair in state.ended],
    }
    content = (json.dumps(document, indent=1) + "\n").encode()
    write_atomically(
        target,
        content,
        what="the scene state ",
        no_directory="an existing, writable directory for the state file",
        no_write="a writable file system with free space",
    )


def read_state(path: str | Path) -> SceneState | None:
    """The state in ``path``; ``None`` when there is no such file."""
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as error:
        raise SceneError(
            f"cannot read the scene state {source}: {error}", expected="a UTF-8 JSON file"
        ) from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise SceneError(
            f"the scene state is not JSON: {error.msg}",
            location=location_in_text(source, text, error.pos),
            expected="a state file written by the scene node",
        ) from None
    return _state_of(document, str(source))


def _state_of(document: Any, file: str) -> SceneState:
    where = SourceLocation(file, 1, 1)
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise SceneError("not a scene state file", location=where, expected=f'"format": "{FORMAT}"')
    if document.get("version") != VERSION:
        raise SceneError(
            f"scene state version {document.get('version')!r}",
            location=where,
            expected=f"version {VERSION}",
        )
    revision = document.get("revision")
    if isinstance(revision, bool) or not isinstance(revision, int) or revision < 1:
        raise SceneError(f"revision is {revision!r}", location=where, expected="an integer ≥ 1")
    sources = document.get("sources")
    session = document.get("session")
    moved = document.get("moved")
    if not (isinstance(sources, list) and all(isinstance(s, str) for s in sources)):
        raise SceneError(f"sources is {sources!r}", location=where, expected="a list of strings")
    if not isinstance(session, str):
        raise SceneError(f"session is {session!r}", location=where, expected="a string")
    if not isinstance(moved, list):
        raise SceneError(f"moved is {moved!r}", location=where, expected="a list")
    return SceneState(
        revision,
        tuple(sources),
        session,
        tuple(_moved(m, where) for m in moved),
        _pairs(document.get("allowed", []), "allowed", where),
        _pairs(document.get("ended", []), "ended", where),
    )


def _pairs(entries: Any, key: str, where: SourceLocation) -> tuple[tuple[str, str], ...]:
    pairs = []
    good = isinstance(entries, list)
    for entry in entries if good else ():
        if not (
            isinstance(entry, list)
            and len(entry) == 2
            and all(isinstance(n, str) and n for n in entry)
            and entry[0] != entry[1]
        ):
            good = False
            break
        a, b = entry
        pairs.append((a, b) if a <= b else (b, a))
    if not good:
        raise SceneError(
            f"{key} is {entries!r}",
            location=where,
            expected="a list of pairs of two different frame names",
        )
    return tuple(sorted(set(pairs)))


def _moved(entry: Any, where: SourceLocation) -> MovedFrame:
    if not isinstance(entry, dict):
        raise SceneError(f"a moved frame is {entry!r}", location=where, expected="an object")
    frame, parent = entry.get("frame"), entry.get("parent")
    T: list[Any] = entry.get("T_parent_frame") or []
    if not (isinstance(frame, str) and frame and isinstance(parent, str) and parent):
        raise SceneError(
            f"a moved frame has frame {frame!r} and parent {parent!r}",
            location=where,
            expected="two frame names",
        )
    numbers = (
        isinstance(T, list)
        and len(T) == 16
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in T)
    )
    if not numbers or not all(math.isfinite(v) for v in T):
        raise SceneError(
            f"frame '{frame}' has T_parent_frame {T!r}",
            location=where,
            expected="16 finite numbers (a 4×4 transform, row-major)",
        )
    matrix = np.array(T, dtype=np.float64).reshape(4, 4)
    rotation = matrix[:3, :3]
    if not (
        np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0])
        and np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6)
    ):
        raise SceneError(
            f"frame '{frame}' has a T_parent_frame that is not a rigid transform",
            location=where,
            expected="a rotation, a translation and a last row 0 0 0 1",
        )
    return MovedFrame(frame, parent, tuple(float(v) for v in T))
