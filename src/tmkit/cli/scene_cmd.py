"""``tmkit scene compile|check|info``: compile scenes, check scene sources, describe
compiled scenes.

* ``tmkit scene check FILES...`` composes the sources in order (URDF, scene files,
  SRDF, compiled scenes) and prints a summary, or the first error with its file, line
  and column. ``--no-meshes`` only checks that mesh files exist (faster).
* ``tmkit scene compile FILES... -o scene.tmks`` writes the composed scene as one
  compiled file. With ``--base FILES...`` the base scene (e.g. the robot) is composed
  first and only what FILES add is written: an environment to load after the robot's
  compiled file.
* ``tmkit scene info scene.tmks`` checks a compiled file (version, size, both
  checksums) and prints its header and summary.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "scene",
        help="compile, check and describe scenes",
        description="Compile scene sources (URDF, .robray scene files, SRDF) to a "
        ".tmks file, check them, or describe a compiled scene.",
    )
    actions = parser.add_subparsers(dest="scene_command", metavar="ACTION", required=True)

    def common(sub: argparse.ArgumentParser) -> None:
        sub.add_argument(
            "--package-dir",
            action="append",
            default=[],
            metavar="DIR",
            help="a directory holding packages for package:// URIs (repeatable)",
        )
        sub.add_argument(
            "--root", default="world", help="the name of the global root frame (default: world)"
        )

    check = actions.add_parser("check", help="check scene sources and summarize the scene")
    check.add_argument("files", nargs="+", metavar="FILE", help="scene sources, in order")
    check.add_argument(
        "--no-meshes", action="store_true", help="check that mesh files exist, do not read them"
    )
    common(check)
    check.set_defaults(run=run_check)

    compile_ = actions.add_parser("compile", help="compile scene sources to one .tmks file")
    compile_.add_argument("files", nargs="+", metavar="FILE", help="scene sources, in order")
    compile_.add_argument(
        "-o", "--output", required=True, type=Path, metavar="OUT", help="the .tmks file to write"
    )
    compile_.add_argument(
        "--base",
        nargs="+",
        default=[],
        metavar="FILE",
        help="sources of a base scene composed first and left out of the output",
    )
    common(compile_)
    compile_.set_defaults(run=run_compile)

    info = actions.add_parser("info", help="check a compiled scene and describe it")
    info.add_argument("file", type=Path, metavar="FILE", help="a .tmks file")
    info.set_defaults(run=run_info)


def _quiet_mesh_readers() -> None:
    # trimesh reports every Collada quirk at WARNING: not the user's business here.
    logging.getLogger("trimesh").setLevel(logging.ERROR)


def run_check(args: argparse.Namespace) -> int:
    from tmkit.scene.compose import load_scene
    from tmkit.scene.summary import format_summary, summarize

    _quiet_mesh_readers()
    graph = load_scene(
        args.files, root=args.root, package_dirs=args.package_dir, load_meshes=not args.no_meshes
    )
    print(format_summary(summarize(graph)))
    return 0


def run_compile(args: argparse.Namespace) -> int:
    from tmkit.scene.compiled import write_compiled
    from tmkit.scene.compose import load_scene
    from tmkit.scene.summary import summarize

    _quiet_mesh_readers()
    base = None
    if args.base:
        base = load_scene(args.base, root=args.root, package_dirs=args.package_dir)
    graph = load_scene([*args.base, *args.files], root=args.root, package_dirs=args.package_dir)
    size = write_compiled(graph, args.output, base=base)
    summary = summarize(graph)
    written = summary.frames - (len(base) if base is not None else 0)
    print(
        f"wrote {args.output}: {size} bytes, {written} frames, {summary.meshes} meshes "
        f"({summary.vertices} vertices)"
    )
    return 0


def run_info(args: argparse.Namespace) -> int:
    from tmkit.scene.compiled import load_fragment, read_info
    from tmkit.scene.summary import format_summary, summarize_frames

    info = read_info(args.file)
    fragment = load_fragment(args.file)
    print(
        f"compiled scene {args.file}: format version {info.version}, {info.file_size} bytes "
        f"({info.tables_size} in tables, {info.data_size} in mesh data), checksums "
        f"{info.tables_checksum:016x} / {info.data_checksum:016x} verified"
    )
    summary = summarize_frames(
        fragment.frames, len(fragment.allowed), fragment.root, fragment.metadata
    )
    print(format_summary(summary))
    return 0
