"""Repair the CMake exports of the ROS 2 wheels for this interpreter.

The ``ros-jazzy-*`` wheels ship exported CMake targets
(``share/*/cmake/*Export.cmake``) that name the include directories of the machine
that built them (``/opt/python/cp311-cp311/include/python3.11`` and that machine's
numpy include). CMake then rejects them ("includes non-existent path"). This
rewrites those paths to this interpreter's, in place and idempotently.

Usage: python scripts/fix_cmake_exports.py PREFIX
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

BUILD_PYTHON_INCLUDE = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
BUILD_NUMPY_INCLUDE = re.compile(
    r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/(?:_core|core)/include"
)


def fix(prefix: Path) -> int:
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = 0
    for path in sorted((prefix / "share").glob("**/*.cmake")):
        text = path.read_text()
        if "/opt/python/" not in text:
            continue
        new = BUILD_NUMPY_INCLUDE.sub(numpy_include, text)
        new = BUILD_PYTHON_INCLUDE.sub(python_include, new)
        if new != text:
            tmp = path.with_suffix(path.suffix + ".tmp")
            tmp.write_text(new)
            tmp.replace(path)
            changed += 1
    return changed


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    prefix = Path(sys.argv[1])
    if not (prefix / "share").is_dir():
        print(f"fix_cmake_exports: {prefix}/share does not exist", file=sys.stderr)
        return 1
    changed = fix(prefix)
    print(f"fix_cmake_exports: rewrote build-machine include paths in {changed} file(s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
