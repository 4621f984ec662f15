"""Animated GIFs written frame by frame, in bounded memory, with one palette for all frames.

GIF holds at most 256 colours a frame. A palette per frame makes colours flicker from
frame to frame; here one global palette is chosen once (median cut over a picture that
stands for the run, e.g. its key frames side by side, see :func:`palette_of`) and every
frame is mapped to its nearest colours without dithering (dithering would make every
frame differ everywhere). Each frame then stores only the rectangle that changed since
the previous one, drawn over it (disposal "do not dispose"), and a frame equal to the
previous one only lengthens the previous one's delay. Frames are written as they come
(Pillow's GIF encoder per frame), so a video of any length needs one frame of memory.

Delays are whole hundredths of a second (the GIF unit): ``round(100 / fps)``, at least 2
(browsers draw faster GIFs at 10 per second).
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from tmkit.render.errors import RenderError

Image = npt.NDArray[np.uint8]
#: Colours of the palette (the GIF maximum).
COLOURS = 256


def palette_of(pictures: list[Image]) -> Any:
    """A palette image (Pillow, mode ``P``) for frames like ``pictures`` (RGB arrays of
    one width): median cut over them stacked."""
    from PIL import Image as PILImage

    if not pictures:
        raise RenderError("no pictures to choose the colours from", expected="one or more")
    stacked = PILImage.fromarray(np.concatenate(pictures, axis=0))
    return stacked.quantize(
        colors=COLOURS, method=PILImage.Quantize.MEDIANCUT, dither=PILImage.Dither.NONE
    )


def delay_centiseconds(fps: float) -> int:
    """The GIF delay of one frame at ``fps`` frames/s."""
    return max(2, round(100.0 / fps))


class GifWriter:
    """Writes one animated GIF to an open binary ``stream`` (see the module docstring);
    ``palette`` comes from :func:`palette_of`. Call :meth:`close` to finish the file."""

    def __init__(self, stream: IO[bytes], palette: Any, fps: float, loop: int = 0) -> None:
        self._stream = stream
        self._palette = palette
        self._delay = delay_centiseconds(fps)
        self._loop = loop
        self._previous: npt.NDArray[np.uint8] | None = None
        self._pending: tuple[Any, tuple[int, int], int] | None = None
        self.frames = 0
        self.size: tuple[int, int] | None = None

    def add(self, picture: Image) -> None:
        """Append one frame (an RGB array of the first frame's size)."""
        from PIL import GifImagePlugin
        from PIL import Image as PILImage

        frame = PILImage.fromarray(np.ascontiguousarray(picture)).quantize(
            palette=self._palette, dither=PILImage.Dither.NONE
        )
        indices = np.asarray(frame)
        if self._previous is None:
            self.size = frame.size
            header, _ = GifImagePlugin.getheader(frame, None, {"loop": self._loop})
            self._write(header)
            self._pending = (frame, (0, 0), 1)
        else:
            if indices.shape != self._previous.shape:
                raise RenderError(
                    f"a frame of {indices.shape[1]}×{indices.shape[0]} pixels in a video of "
                    f"{self._previous.shape[1]}×{self._previous.shape[0]}",
                    expected="frames of one size",
                )
            changed = indices != self._previous
            if not changed.any():
                assert self._pending is not None  # written after the first frame
                image, offset, count = self._pending
                self._pending = (image, offset, count + 1)
            else:
                self._flush()
                rows, columns = (
                    np.flatnonzero(changed.any(axis=1)),
                    np.flatnonzero(changed.any(axis=0)),
                )
                box = (int(columns[0]), int(rows[0]), int(columns[-1]) + 1, int(rows[-1]) + 1)
                self._pending = (frame.crop(box), (box[0], box[1]), 1)
        self._previous = indices
        self.frames += 1

    def _flush(self) -> None:
        from PIL import GifImagePlugin

        if self._pending is None:
            return
        image, offset, count = self._pending
        delay = min(count * self._delay, 0xFFFF)
        self._write(GifImagePlugin.getdata(image, offset, duration=delay * 10, disposal=1))
        self._pending = None

    def _write(self, parts: list[bytes]) -> None:
        for part in parts:
            self._stream.write(part)

    def close(self) -> None:
        """Write the last frame and the trailer."""
        if self._previous is None:
            raise RenderError("a video without frames", expected="at least one frame")
        self._flush()
        self._stream.write(b";")

    def __enter__(self) -> GifWriter:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if kind is None:
            self.close()


def write_gif(path: Path, pictures: list[Image], fps: float, palette: Any | None = None) -> None:
    """Write ``pictures`` as an animated GIF at ``path`` (not atomically: for small files
    and tests; the render job writes through :func:`tmkit.render.files.atomic_output`)."""
    with path.open("wb") as stream, GifWriter(stream, palette or palette_of(pictures), fps) as gif:
        for picture in pictures:
            gif.add(picture)
