"""Writing a file of the scene layer atomically: the whole content or nothing.

The content goes to a temporary file beside the target, is flushed and synced, then
replaces the target in one rename; on any failure (or an interrupt) the temporary file
is removed and the target is left as it was. Failures are :class:`SceneError` s naming
the file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from tmkit.scene.errors import SceneError


def write_atomically(
    target: Path, content: bytes, *, what: str, no_directory: str, no_write: str
) -> None:
    """Write ``content`` to ``target``. Errors say "cannot write {what}{target}", expecting
    ``no_directory`` when no temporary file can be made there, ``no_write`` when writing
    or renaming it fails."""
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    except OSError as error:
        raise SceneError(
            f"cannot write {what}{target}: {error.strerror}", expected=no_directory
        ) from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(content)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, target)
    except OSError as error:
        Path(temporary).unlink(missing_ok=True)
        raise SceneError(
            f"cannot write {what}{target}: {error.strerror}", expected=no_write
        ) from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
