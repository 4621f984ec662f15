"""``tmkit``: the command-line front end.

Each subcommand lives in a module ``tmkit.cli.<name>_cmd`` that defines
``register(subparsers)``; it adds its parser and sets ``run`` (a function taking the
parsed arguments and returning the exit status). Command modules import only what
their parsers need; heavy libraries are imported inside ``run``.

Errors the core raises on purpose (:class:`tmkit.errors.TmkitError`) are printed as
one clear message and give exit status 1; Ctrl-C gives 130.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Callable, Sequence

from tmkit import __version__
from tmkit.errors import TmkitError

Run = Callable[[argparse.Namespace], int]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tmkit",
        description="Task-motion planning and execution for robot manipulation (ROS 2).",
    )
    parser.add_argument("--version", action="version", version=f"tmkit {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    package = importlib.import_module("tmkit.cli")
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.endswith("_cmd"):
            module = importlib.import_module(f"tmkit.cli.{info.name}")
            module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    run: Run | None = getattr(args, "run", None)
    if run is None:
        parser.print_help()
        return 2
    try:
        return run(args)
    except TmkitError as error:
        print(f"tmkit {args.command}: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. `tmkit task ... | head`
        return 0


if __name__ == "__main__":
    sys.exit(main())
