"""Driverless output: the native image full-screen on the Portrait's screen (Qt).

The only module of ``lgp`` that imports Qt (PySide6), and only when used. The writer reads
the calibration itself (given, or from the calibration drive / USB HID via
:func:`hol2lfd_qt.lgp.discovery.find_calibration`), interleaves the quilt with
:func:`hol2lfd_qt.quilt.native_image` and shows the result 1:1 in a frameless full-screen
window on the Qt screen whose size is the panel's (1536 × 2048 for the Portrait).
Escape, Q or a double click closes it (the way back).
"""

from __future__ import annotations

import os
import sys

import numpy as np
from PySide6.QtCore import Qt, Signal  # Qt is allowed in lgp only here
from PySide6.QtGui import QGuiApplication, QImage, QPainter
from PySide6.QtWidgets import QApplication, QWidget

from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.discovery import find_calibration
from hol2lfd_qt.lgp.interface import BaseDisplay, DisplayInfo, prepare_quilt
from hol2lfd_qt.quilt.layout import QuiltLayout
from hol2lfd_qt.quilt.native import native_image


def ensure_application() -> QGuiApplication:
    """The running Q(Gui)Application, or a new QApplication when a platform is usable.

    Returns
    -------
    QGuiApplication

    Raises
    ------
    DeviceError
        On Linux without DISPLAY, WAYLAND_DISPLAY or QT_QPA_PLATFORM.
    """
    app = QGuiApplication.instance()
    if app is not None:
        return app
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
        or os.environ.get("QT_QPA_PLATFORM")
    ):
        raise DeviceError(
            "no graphical session (no DISPLAY / WAYLAND_DISPLAY) for the driverless window",
            transport="window",
        )
    return QApplication(sys.argv[:1])


def screen_size_px(screen) -> tuple[int, int]:
    """Screen size in device pixels.

    Parameters
    ----------
    screen : QScreen
        The screen.

    Returns
    -------
    (int, int)
        Width and height (logical size times the device pixel ratio).
    """
    geometry = screen.geometry()
    ratio = screen.devicePixelRatio()
    return round(geometry.width() * ratio), round(geometry.height() * ratio)


def find_portrait_screen(calibration: Calibration, screen_name: str | None = None):
    """The Qt screen whose size equals the panel's (or the one named ``screen_name``).

    Parameters
    ----------
    calibration : Calibration
        The panel's calibration (its ``screen_w`` x ``screen_h`` pixels).
    screen_name : str, optional
        Qt name of the screen to use instead of matching the size.

    Returns
    -------
    QScreen

    Raises
    ------
    DeviceError
        No such screen (the message lists the screens), or no graphical session.
    """
    ensure_application()
    screens = QGuiApplication.screens()
    wanted = (calibration.screen_w, calibration.screen_h)
    for screen in screens:
        if screen_name is not None:
            if screen.name() == screen_name:
                return screen
        elif screen_size_px(screen) == wanted:
            return screen
    listing = (
        ", ".join(f"{s.name()} {screen_size_px(s)[0]}×{screen_size_px(s)[1]}" for s in screens)
        or "none"
    )
    what = f"named '{screen_name}'" if screen_name else f"of {wanted[0]}×{wanted[1]} pixels"
    raise DeviceError(
        f"no screen {what} (the Looking Glass over HDMI); screens: {listing}", transport="window"
    )


def to_qimage(image: np.ndarray) -> QImage:
    """A QImage owning a copy of a uint8 (H, W, 3) RGB array.

    Parameters
    ----------
    image : numpy.ndarray
        uint8 (H, W, 3).

    Returns
    -------
    QImage
        Format RGB888.
    """
    image = np.ascontiguousarray(image, dtype=np.uint8)
    h, w = image.shape[:2]
    return QImage(image.data, w, h, 3 * w, QImage.Format.Format_RGB888).copy()


class NativeWindow(QWidget):
    """Frameless window painting one native image 1:1 (Escape / Q / double click close)."""

    closed = Signal()

    def __init__(self, image: np.ndarray):
        super().__init__(None, Qt.WindowType.FramelessWindowHint | Qt.WindowType.Window)
        self.setWindowTitle("hol2lfd — Looking Glass")
        self.setCursor(Qt.CursorShape.BlankCursor)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)
        self.set_image(image)

    def set_image(self, image: np.ndarray) -> None:
        """Show another image (repainted at the next event loop turn).

        Parameters
        ----------
        image : numpy.ndarray
            uint8 (H, W, 3) native image.
        """
        self._image = to_qimage(image)
        self.update()

    def paintEvent(self, event) -> None:  # noqa: N802 (Qt API)
        painter = QPainter(self)
        painter.fillRect(self.rect(), Qt.GlobalColor.black)
        painter.drawImage(0, 0, self._image)
        painter.end()

    def keyPressEvent(self, event) -> None:  # noqa: N802
        if event.key() in (Qt.Key.Key_Escape, Qt.Key.Key_Q):
            self.close()
        else:
            super().keyPressEvent(event)

    def mouseDoubleClickEvent(self, event) -> None:  # noqa: N802
        self.close()

    def closeEvent(self, event) -> None:  # noqa: N802
        self.closed.emit()
        super().closeEvent(event)


class WindowDisplay(BaseDisplay):
    """Driverless display: interleave here, show full-screen on the Portrait's screen.

    Parameters
    ----------
    calibration : Calibration, optional
        Default: :func:`~hol2lfd_qt.lgp.discovery.find_calibration` (drive, then USB).
    screen_name : str, optional
        Use the Qt screen of that name instead of matching the panel size.
    usb_backend, drive_roots
        Passed to discovery when no calibration is given.

    Notes
    -----
    ``show``/``hide``/``close`` create and change widgets: call them from the Qt GUI
    thread. A QApplication is created when none exists (the CLI).
    """

    transport = "window"

    def __init__(
        self,
        calibration: Calibration | None = None,
        *,
        screen_name: str | None = None,
        usb_backend=None,
        drive_roots=None,
    ):
        if calibration is None:
            calibration = find_calibration(usb_backend, drive_roots)
        self.calibration = calibration
        self.app = ensure_application()
        self.screen = find_portrait_screen(calibration, screen_name)
        self.window: NativeWindow | None = None
        self.native: np.ndarray | None = None

    def info(self) -> DisplayInfo:
        """The screen and calibration used.

        Returns
        -------
        DisplayInfo
            The screen's name, the calibration, the Portrait layout and the screen geometry.
        """
        return DisplayInfo(
            transport="window",
            name=self.screen.name(),
            calibration=self.calibration,
            hwid=self.calibration.hwid,
            default_layout=QuiltLayout.portrait(),
            extra={"screen_geometry": self.screen.geometry().getRect()},
        )

    def show(self, quilt, layout: QuiltLayout | None = None) -> np.ndarray:
        """Interleave ``quilt`` and show it; returns the native image shown.

        Parameters
        ----------
        quilt : str, Path or numpy.ndarray
            A quilt file or a uint8 (H, W, 3) array.
        layout : QuiltLayout, optional
            See :func:`~hol2lfd_qt.lgp.interface.prepare_quilt`.

        Returns
        -------
        numpy.ndarray
            uint8 (screen_h, screen_w, 3).

        Raises
        ------
        ParameterError
            See :func:`~hol2lfd_qt.lgp.interface.prepare_quilt`.
        """

        prepared = prepare_quilt(quilt, layout, need_bytes=False, need_array=True)
        self.native = native_image(prepared.array, prepared.layout, self.calibration)
        if self.window is None:
            self.window = NativeWindow(self.native)
        else:
            self.window.set_image(self.native)
        self.window.setScreen(self.screen)
        self.window.setGeometry(self.screen.geometry())
        self.window.showFullScreen()
        handle = self.window.windowHandle()
        if handle is not None and handle.screen() is not self.screen:
            handle.setScreen(self.screen)
            self.window.setGeometry(self.screen.geometry())
            self.window.showFullScreen()
        if QGuiApplication.platformName() != "offscreen":
            self.window.raise_()
        self.app.processEvents()
        return self.native

    def hide(self) -> None:
        """Hide the window (it can be shown again)."""
        if self.window is not None:
            self.window.hide()
            self.app.processEvents()

    def wait_closed(self) -> None:
        """Run the Qt event loop until the window is closed (for the CLI)."""
        if self.window is None or not self.window.isVisible():
            return
        from PySide6.QtCore import QEventLoop

        loop = QEventLoop()
        self.window.closed.connect(loop.quit)
        loop.exec()

    def close(self) -> None:
        """Close and delete the window."""
        if self.window is not None:
            self.window.close()
            self.window.deleteLater()
            self.window = None
            self.app.processEvents()
