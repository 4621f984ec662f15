"""Resolve file references of scene sources: relative paths, ``file://`` and
``package://`` URIs.

``package://PKG/rest`` is looked up as ``DIR/PKG/rest`` in each directory of a
:class:`SearchPath`. The default search path (:func:`default_search_path`) is built
when asked, from: directories given by the caller, ``$TMKIT_PACKAGE_PATH`` (``:``-
separated), the ``share`` directory of every ament prefix (``$AMENT_PREFIX_PATH``),
the parent directories of ``$ROS_PACKAGE_PATH`` entries, and
``<site-packages>/cmeel.prefix/share`` of this interpreter (where example-robot-data
installs the Baxter model).
"""

from __future__ import annotations

import os
import site
import sys
import sysconfig
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote, urlparse

from tmkit.errors import SourceLocation
from tmkit.scene.errors import SceneError


@dataclass(frozen=True)
class SearchPath:
    """Directories in which ``package://`` URIs are looked up, in order."""

    dirs: tuple[Path, ...] = ()

    def extended(self, dirs: Iterable[str | Path]) -> SearchPath:
        """This search path with ``dirs`` searched first."""
        return SearchPath((*(Path(d) for d in dirs), *self.dirs))


def default_search_path(extra: Iterable[str | Path] = ()) -> SearchPath:
    """The search path of this machine (see the module docstring), ``extra`` first."""
    dirs: list[Path] = [Path(d) for d in extra]
    for entry in os.environ.get("TMKIT_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            dirs.append(Path(entry))
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share")
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            dirs.append(Path(entry).parent)
    site_dirs = [*site.getsitepackages(), sysconfig.get_paths()["purelib"]]
    if hasattr(site, "getusersitepackages") and site.ENABLE_USER_SITE:
        site_dirs.append(site.getusersitepackages())
    site_dirs.extend(p for p in sys.path if p.endswith("site-packages"))
    for site_dir in site_dirs:
        dirs.append(Path(site_dir) / "cmeel.prefix" / "share")
    unique: list[Path] = []
    for d in dirs:
        if d not in unique and d.is_dir():
            unique.append(d)
    return SearchPath(tuple(unique))


def resolve(
    reference: str,
    relative_to: Path,
    search_path: SearchPath,
    location: SourceLocation | None = None,
    what: str = "file",
) -> Path:
    """The existing file that ``reference`` names.

    Relative paths are relative to the directory ``relative_to``. Raises
    :class:`SceneError` at ``location`` when nothing is found, listing where it looked.
    """
    if reference.startswith("package://"):
        rest = reference[len("package://") :]
        package, _, inner = rest.partition("/")
        if not package or not inner:
            raise SceneError(
                f"malformed package URI '{reference}'",
                location=location,
                expected="package://PACKAGE/path/inside/it",
            )
        tried = [d / package / inner for d in search_path.dirs]
        for candidate in tried:
            if _is_file(candidate):
                return candidate
        looked = ", ".join(str(d) for d in search_path.dirs) or "no directories"
        raise SceneError(
            f"{what} not found: '{reference}' (package '{package}' searched in: {looked})",
            location=location,
            expected="a package directory on the search path (--package-dir DIR, "
            "TMKIT_PACKAGE_PATH or AMENT_PREFIX_PATH)",
        )
    if reference.startswith("file://"):
        path = Path(unquote(urlparse(reference).path))
    else:
        path = Path(reference)
        if not path.is_absolute():
            path = relative_to / path
    if _is_file(path):
        return path
    raise SceneError(
        f"{what} not found: '{reference}' (looked for {path})",
        location=location,
        expected=f"an existing {what}",
    )


def _is_file(path: Path) -> bool:
    """Whether ``path`` is a file; a name the system cannot look up at all (too long,
    or with a NUL) is no file rather than an ``OSError``."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False
