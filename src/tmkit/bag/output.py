"""Output files of a recording: never overwrite, take the next free name.

``run.mcap`` is used if it does not exist, otherwise ``run_1.mcap``, ``run_2.mcap``...
The name is taken by creating the file exclusively (``O_CREAT | O_EXCL``), so two
recorders started at once never write to the same file, and a restarted recorder
continues in a new file.
"""

from __future__ import annotations

import os
from pathlib import Path

from tmkit.bag.errors import BagError

#: How many numbered names are tried before giving up.
MAX_SUFFIX = 100_000


def candidate_path(path: Path, index: int) -> Path:
    """The ``index``-th name for ``path``: itself for 0, then ``stem_<index><suffix>``."""
    if index == 0:
        return path
    return path.with_name(f"{path.stem}_{index}{path.suffix}")


def describe_os_error(error: OSError) -> str:
    """``No space left on device`` and the like, without Python's decoration."""
    return error.strerror or str(error)


def create_exclusive(path: Path) -> tuple[Path, int]:
    """Create the first free name for ``path`` and open it for writing.

    Missing parent directories are created. Returns the path that was taken and its
    file descriptor (the caller closes it). Raises :class:`BagError` naming the path
    when it cannot be created (a parent is a file, no permission, read-only or full
    file system...).
    """
    path = Path(path)
    if path.name in ("", ".", ".."):
        raise BagError(
            f"{path}: the output is not a file name", expected="a path like out/run.mcap"
        )
    blocking = next((p for p in (path.parent, *path.parent.parents) if p.exists()), None)
    if blocking is not None and not blocking.is_dir():
        raise BagError(f"{path}: cannot create the output: {blocking} is not a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BagError(
            f"{path}: cannot create the output directory {path.parent}: {describe_os_error(error)}"
        ) from error
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    for index in range(MAX_SUFFIX):
        candidate = candidate_path(path, index)
        try:
            return candidate, os.open(candidate, flags, 0o644)
        except FileExistsError:  # also an existing directory of that name
            continue
        except OSError as error:
            raise BagError(
                f"{candidate}: cannot create the output: {describe_os_error(error)}"
            ) from error
    raise BagError(
        f"{path}: every name up to {candidate_path(path, MAX_SUFFIX - 1).name} exists",
        expected="a new output name",
    )


def write_all(fd: int, data: bytes | memoryview) -> None:
    """Write all of ``data`` to ``fd`` (``os.write`` may write less than asked)."""
    view = memoryview(data)
    while view:
        written = os.write(fd, view)
        view = view[written:]
