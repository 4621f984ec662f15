"""Atomic outputs: a file appears complete under its name, or not at all.

:func:`atomic_output` hands out a temporary path in the target's directory (so the final
``os.replace`` is a rename on one file system); when the block ends without an error the
temporary file replaces the target, otherwise it is removed and the target, if it existed,
is left as it was.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

from tmkit.render.errors import RenderError


def _describe(error: OSError) -> str:
    return error.strerror or str(error)


def ensure_directory(directory: Path) -> Path:
    """``directory``, created with its parents if needed (``RenderError`` if it cannot be)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise RenderError(
            f"cannot create output directory {directory}: {_describe(error)}"
        ) from None
    if not directory.is_dir():
        raise RenderError(f"output path {directory} is not a directory", expected="a directory")
    return directory


@contextlib.contextmanager
def atomic_output(target: Path) -> Iterator[Path]:
    """A temporary path to write ``target``'s content to; it becomes ``target`` when the
    block succeeds. The temporary file keeps the target's suffix (some writers choose the
    format by it) and gets the permissions of a new file (the umask applies)."""
    target = Path(target)
    temporary = target.with_name(f".{target.name}.{secrets.token_hex(6)}.part{target.suffix}")
    try:
        os.close(os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as error:
        raise RenderError(f"cannot write {target}: {_describe(error)}") from None
    try:
        yield temporary
        os.replace(temporary, target)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        raise RenderError(f"cannot write {target}: {_describe(error)}") from None
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_bytes_atomically(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` atomically."""
    with atomic_output(target) as temporary:
        temporary.write_bytes(data)
