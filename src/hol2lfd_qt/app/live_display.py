"""Showing live quilts on a display, fast, without writing to the user's folders.

:class:`LiveSink` wraps a display of :mod:`hol2lfd_qt.lgp` (or anything with a
``show(quilt, layout)`` or ``send(quilt, layout)`` method):

* the HoloPlay Service (``transport == "service"``) gets the raw pixels (an uncompressed
  BMP, ``show(..., encoding="bmp")``) where its client offers that encoding, else a
  *stored* PNG (no deflate: about 0.1 s for 3360², where a deflated one costs 1–2 s)
  written to a temporary file that is removed as soon as the service has the bytes;
* the Bridge (``transport == "bridge"``) reads the quilt by path: a stored PNG in a
  temporary folder (``hol2lfd-live-*`` under the system's temporary folder), named with
  the ``_qs`` convention (with ``z<zoom>f<focus>`` when set); a file is removed once the
  next one is shown (Bridge may still be loading the one it was given), the last and
  the folder on :meth:`LiveSink.close`;
* any other display gets the uint8 array itself;
* ``None``: nothing is shown here -- the caller shows each event's quilt itself. That is
  how the driverless window (``lgp.window``, whose widgets live in the Qt GUI thread) is
  driven: the GUI shows ``ev.quilt.quilt`` on it when a coarse/full event arrives.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from hol2lfd_qt.quilt.naming import quilt_filename


def encode_stored_png(quilt: np.ndarray) -> bytes:
    """PNG file bytes of a uint8 (H, W, 3) array, stored (no deflate, no row filter).

    Parameters
    ----------
    quilt : ndarray
        uint8 (H, W, 3).

    Returns
    -------
    bytes

    >>> from PIL import Image
    >>> import io
    >>> q = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    >>> bool((np.asarray(Image.open(io.BytesIO(encode_stored_png(q)))) == q).all())
    True
    """
    import imagecodecs

    return imagecodecs.png_encode(
        np.ascontiguousarray(quilt), level=0, filter=imagecodecs.PNG.FILTER.NONE
    )


def _takes_encoding(display) -> bool:
    """Whether ``display.show`` takes ``encoding=`` (the service client's fast encodings)."""
    import inspect

    try:
        return "encoding" in inspect.signature(display.show).parameters
    except (TypeError, ValueError):
        return False


class LiveSink:
    """Shows live quilts on ``display`` (see the module docstring).

    Parameters
    ----------
    display : object or None
        A ``hol2lfd_qt.lgp`` display, or anything with ``show(quilt, layout)`` /
        ``send(quilt, layout)``; None: the caller shows the quilts (the window).
    name : str
        Stem of the temporary quilt files.
    """

    def __init__(self, display, *, name: str = "hol2lfd_live"):
        self.display = display
        self.name = name
        self.transport = getattr(display, "transport", "")
        self.folder: Path | None = None
        self.shown_file: Path | None = None
        #: focus and zoom keys of the Bridge's file names (None: left out)
        self.focus: float | None = None
        self.zoom: float | None = None
        self._count = 0

    def _file(self, quilt: np.ndarray, layout) -> Path:
        if self.folder is None:
            self.folder = Path(tempfile.mkdtemp(prefix="hol2lfd-live-"))
        self._count += 1
        name = quilt_filename(
            f"{self.name}{self._count}", layout, "png", zoom=self.zoom, focus=self.focus
        )
        path = self.folder / name
        path.write_bytes(encode_stored_png(quilt))
        return path

    def show(self, quilt: np.ndarray, layout) -> None:
        """Show one quilt (uint8 (H, W, 3) of ``layout``).

        Parameters
        ----------
        quilt : ndarray
        layout : QuiltLayout

        Raises
        ------
        DeviceError
            The display refused it.
        """
        if self.display is None:
            return
        if self.transport == "service" and _takes_encoding(self.display):
            self.display.show(quilt, layout, encoding="bmp")
            return
        if self.transport in ("service", "bridge"):
            path = self._file(quilt, layout)
            try:
                self.display.show(path, layout)
            except BaseException:
                path.unlink(missing_ok=True)
                raise
            if self.transport == "service":  # the service has the bytes
                path.unlink(missing_ok=True)
            else:
                previous, self.shown_file = self.shown_file, path
                if previous is not None:
                    previous.unlink(missing_ok=True)
            return
        show = getattr(self.display, "show", None) or self.display.send
        show(quilt, layout)

    def close(self) -> None:
        """Remove the temporary files (the display itself is the caller's to close)."""
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)
            self.folder = None
        self.shown_file = None
