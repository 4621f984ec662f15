"""Compose one scene graph from several sources given in order, as TMKit did.

A typical scene is a robot URDF, then scene files that attach tables and objects to its
frames or to the world, then allowed-collision files (scene files of
``allow_collision`` lines, or an SRDF). Sources are picked by suffix:

* ``.urdf`` — a robot (:mod:`tmkit.scene.urdf`);
* ``.srdf`` — allowed collisions (:mod:`tmkit.scene.srdf`);
* ``.robray``, ``.curly``, ``.tmk`` — TMKit scene files (:mod:`tmkit.scene.evaluate`);
* ``.tmks`` — a compiled scene (:mod:`tmkit.scene.compiled`), e.g. a robot compiled
  ahead of time that environment files then extend.

A source may be a path or a ``package://`` URI; a scene file may also ``include`` any
of these (an extension of the original, which included only scene files). An included
file is read once per load; including a file that is being read is an include cycle.
All sources share one environment of defs and classes. Parents are resolved after the
last source, so a frame may name a parent defined later.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from tmkit.errors import SourceLocation, location_in_text, one_of
from tmkit.scene.errors import SceneError
from tmkit.scene.evaluate import SceneFileEvaluator
from tmkit.scene.frame import Frame
from tmkit.scene.geometry import MeshData
from tmkit.scene.graph import DEFAULT_ROOT, SceneGraph, SceneMetadata
from tmkit.scene.lexer import SourceText
from tmkit.scene.meshes import MeshCache
from tmkit.scene.packages import SearchPath, default_search_path, resolve
from tmkit.scene.parser import parse
from tmkit.scene.srdf import AllowedPair, import_srdf
from tmkit.scene.syntax import Span

SCENE_SUFFIXES = (".robray", ".curly", ".tmk")
SOURCE_SUFFIXES = (".urdf", ".srdf", *SCENE_SUFFIXES, ".tmks")


def load_scene(
    sources: Sequence[str | Path],
    *,
    root: str = DEFAULT_ROOT,
    search_path: SearchPath | None = None,
    package_dirs: Iterable[str | Path] = (),
    load_meshes: bool = True,
    mesh_cache: MeshCache | None = None,
) -> SceneGraph:
    """The scene graph composed of ``sources`` in order (see the module docstring).

    ``package_dirs`` are searched first for ``package://`` URIs, before
    ``search_path`` (default: :func:`~tmkit.scene.packages.default_search_path`).
    With ``load_meshes=False`` mesh files are only checked to exist (their
    :class:`~tmkit.scene.geometry.Mesh` has ``data=None``): quick checks. A
    ``mesh_cache`` shared by several loads reads each mesh file once for all of them.
    """
    if not sources:
        raise SceneError("no scene sources given", expected="one or more scene files")
    path = (search_path or default_search_path()).extended(package_dirs)
    meshes = (mesh_cache if mesh_cache is not None else MeshCache()) if load_meshes else None
    composer = _Composer(root, path, meshes)
    for source in sources:
        composer.top_level(str(source))
    return composer.finish()


class _Composer:
    """Collects frames and allowed pairs from every source (a SceneSink)."""

    def __init__(self, root: str, search_path: SearchPath, meshes: MeshCache | None) -> None:
        self.root = root
        self.search_path = search_path
        self.meshes = meshes
        self.frames: dict[str, Frame] = {}
        self.parent_spans: dict[str, Span | None] = {}
        self.allowed: list[AllowedPair] = []
        self.evaluator = SceneFileEvaluator(self, root)
        self.reading: list[Path] = []
        self.done: set[Path] = set()
        self.sources: list[str] = []
        self.urdf_paths: list[str] = []
        self.robot_description = ""

    # ------------------------------------------------------------ sources
    def top_level(self, reference: str) -> None:
        path = resolve(reference, Path.cwd(), self.search_path, None, "scene source")
        self.sources.append(reference)
        self.read(path, _display(path) if "://" in reference else reference, None)

    def include(self, reference: str, span: Span, directory: Path) -> None:
        location = span.location()
        path = resolve(reference, directory, self.search_path, location, "included file")
        key = path.resolve()
        if key in (p.resolve() for p in self.reading):
            chain = " -> ".join(str(p) for p in [*self.reading, path])
            raise SceneError(
                f"include cycle: {chain}",
                location=location,
                expected="files that do not include themselves",
            )
        if key in self.done:
            return
        self.read(path, _display(path), location)

    def read(self, path: Path, name: str, location: SourceLocation | None) -> None:
        suffix = path.suffix.lower()
        if suffix not in SOURCE_SUFFIXES:
            raise SceneError(
                f"cannot tell what kind of scene source '{name}' is",
                location=location,
                expected="a file ending in one of: " + ", ".join(SOURCE_SUFFIXES),
            )
        self.reading.append(path)
        try:
            if suffix == ".urdf":
                self.read_urdf(path, name)
            elif suffix == ".srdf":
                self.allowed.extend(import_srdf(path, name))
            elif suffix == ".tmks":
                self.read_compiled(path, name)
            else:
                self.read_scene_file(path, name)
        finally:
            self.reading.pop()
        self.done.add(path.resolve())

    def read_scene_file(self, path: Path, name: str) -> None:
        try:
            data = path.read_bytes()
        except OSError as error:
            raise SceneError(
                f"cannot read scene file {name}: {error.strerror}", expected="a readable file"
            ) from None
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as error:
            good = len(data[: error.start].decode("utf-8"))
            shown = data.decode("utf-8", errors="replace")
            raise SceneError(
                f"byte 0x{data[error.start]:02x} is not UTF-8 text",
                location=location_in_text(name, shown, good),
                expected="a UTF-8 text file",
            ) from None
        self.evaluator.evaluate_file(parse(SourceText(name, text)), path.parent)

    def read_urdf(self, path: Path, name: str) -> None:
        from tmkit.scene.urdf import import_urdf

        robot = import_urdf(
            path,
            root=self.root,
            search_path=self.search_path,
            meshes=self.meshes,
            display_name=name,
        )
        for frame in robot.frames:
            self.add_frame(frame, None)
        if not self.robot_description:
            self.robot_description = robot.text
        self.urdf_paths.append(str(path))

    def read_compiled(self, path: Path, name: str) -> None:
        from tmkit.scene.compiled import load_compiled

        graph = load_compiled(path)
        for frame in graph.frames():
            self.add_frame(frame, None, source=name)
        for a, b in sorted(graph.allowed_collisions):
            self.allowed.append(AllowedPair(a, b))
        if not self.robot_description:
            self.robot_description = graph.metadata.robot_description
        self.urdf_paths.extend(graph.metadata.urdf_paths)

    # ------------------------------------------------------------ the sink
    def add_frame(self, frame: Frame, parent_span: Span | None, source: str = "") -> None:
        old = self.frames.get(frame.name)
        if old is not None or frame.name == self.root:
            first = "" if old is None else f" (first defined at {old.origin or 'a compiled scene'})"
            what = "the global root's name" if old is None else "a frame name used before"
            raise SceneError(
                f"duplicate frame '{frame.name}'{first}"
                + (f" in compiled scene {source}" if source else ""),
                location=frame.origin,
                expected=f"a new name ('{frame.name}' is {what})",
            )
        self.frames[frame.name] = frame
        self.parent_spans[frame.name] = parent_span

    def add_allowed(self, a: str, span_a: Span, b: str, span_b: Span) -> None:
        self.allowed.append(AllowedPair(a, b, span_a.location(), span_b.location()))

    def geometry_context(self) -> _Composer:
        return self

    def mesh(self, reference: str, span: Span, directory: Path) -> tuple[Path, MeshData | None]:
        location = span.location()
        path = resolve(reference, directory, self.search_path, location, "mesh file")
        return path, (self.meshes.load(path, location) if self.meshes is not None else None)

    # ------------------------------------------------------------ the result
    def finish(self) -> SceneGraph:
        names = [self.root, *self.frames]
        for frame in self.frames.values():
            if frame.parent != self.root and frame.parent not in self.frames:
                span = self.parent_spans.get(frame.name)
                raise SceneError(
                    f"unknown parent frame '{frame.parent}' of frame '{frame.name}'",
                    location=span.location() if span is not None else frame.origin,
                    expected=one_of(n for n in names if n != frame.name),
                )
        for pair in self.allowed:
            for frame_name, location in (
                (pair.frame_a, pair.location_a),
                (pair.frame_b, pair.location_b),
            ):
                if frame_name not in self.frames:
                    raise SceneError(
                        f"allowed collision names unknown frame '{frame_name}'",
                        location=location,
                        expected=one_of(self.frames),
                    )
            if pair.frame_a == pair.frame_b:
                raise SceneError(
                    f"allowed collision of frame '{pair.frame_a}' with itself",
                    location=pair.location_b,
                    expected="two different frames",
                )
        metadata = SceneMetadata(
            sources=tuple(self.sources),
            robot_description=self.robot_description,
            urdf_paths=tuple(self.urdf_paths),
        )
        return SceneGraph.from_frames(
            self.frames.values(),
            root=self.root,
            allowed=((p.frame_a, p.frame_b) for p in self.allowed),
            metadata=metadata,
        )


def _display(path: Path) -> str:
    """``path`` relative to the working directory when it is below it (for messages)."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)
