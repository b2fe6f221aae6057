"""File transport: write the quilt with the ``_qs`` naming for any other player."""

from __future__ import annotations

import shutil
from pathlib import Path

from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.interface import BaseDisplay, DisplayInfo, prepare_quilt
from hol2lfd_qt.quilt.io import load_quilt, save_quilt
from hol2lfd_qt.quilt.layout import QuiltLayout
from hol2lfd_qt.quilt.naming import quilt_filename


class FileDisplay(BaseDisplay):
    """Writes each shown quilt to a file.

    Parameters
    ----------
    address : str or Path, optional
        An output folder (the file is named ``<name>_qs<cols>x<rows>a<aspect>.png``), or a
        file path ending in .png/.jpg. Default: the current folder.
    name : str
        Name stem used inside a folder.
    calibration : Calibration, optional
        Reported by :meth:`info` (the file transport knows no display of its own).
    """

    transport = "file"

    def __init__(
        self,
        address: str | Path | None = None,
        *,
        name: str = "quilt",
        calibration: Calibration | None = None,
    ):
        self.target = Path(address) if address else Path.cwd()
        self.name = name
        self.calibration = calibration
        self.written: list[Path] = []

    def info(self) -> DisplayInfo:
        """A description of the target (no device).

        Returns
        -------
        DisplayInfo
            The calibration given to the constructor and the Portrait layout.
        """
        return DisplayInfo(
            transport="file",
            name="file",
            calibration=self.calibration,
            default_layout=QuiltLayout.portrait(),
            address=str(self.target),
        )

    def _path_for(self, layout: QuiltLayout, source: Path | None) -> Path:
        if self.target.suffix.lower() in (".png", ".jpg", ".jpeg"):
            return self.target
        ext = source.suffix.lstrip(".") if source is not None else "png"
        return self.target / quilt_filename(self.name, layout, ext=ext)

    def show(self, quilt, layout: QuiltLayout | None = None) -> Path:
        """Write the quilt; return the path written (a copy of a file, or a new PNG).

        Parameters
        ----------
        quilt : str, Path or numpy.ndarray
            A quilt file (copied as is when its suffix matches the target's), or a uint8
            (H, W, 3) array (saved with its sidecar).
        layout : QuiltLayout, optional
            See :func:`~hol2lfd_qt.lgp.interface.prepare_quilt`.

        Returns
        -------
        Path

        Raises
        ------
        ParameterError
            See :func:`~hol2lfd_qt.lgp.interface.prepare_quilt`.
        """
        prepared = prepare_quilt(quilt, layout, need_bytes=False)
        path = self._path_for(prepared.layout, prepared.path)
        if prepared.path is not None and path.suffix.lower() == prepared.path.suffix.lower():
            if path.resolve() != prepared.path.resolve():
                with atomic_path(path) as tmp:
                    shutil.copyfile(prepared.path, tmp)
        else:
            array = prepared.array
            if array is None:
                array = load_quilt(prepared.path)[0]
            save_quilt(path, array, prepared.layout, {"written_by": "hol2lfd send"})
        self.written.append(path)
        return path

    def hide(self) -> None:
        """Nothing to hide for a file."""

    def close(self) -> None:
        """Nothing to release."""
        pass
