"""Reusable widgets: an image view with zoom and pan, a path field that accepts drops, spin
boxes that ignore the wheel unless focused, the status banner and the status-bar label."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from PySide6.QtCore import QRectF, QSize, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QImage, QPainter, QPen, QPixmap
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QFileDialog,
    QGraphicsPixmapItem,
    QGraphicsRectItem,
    QGraphicsScene,
    QGraphicsView,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from hol2lfd_qt.gui.models import SessionModel, Status, elide_words, to_uint8_rgb


def array_to_qimage(image: np.ndarray) -> QImage:
    """A copy of ``image`` (float [0,1] or uint8/uint16, grey or RGB) as an RGB888 QImage."""
    rgb = to_uint8_rgb(image)
    h, w, _ = rgb.shape
    qimg = QImage(rgb.data, w, h, 3 * w, QImage.Format.Format_RGB888)
    return qimg.copy()  # own the pixels; ``rgb`` may go away


class ScrollContentLayout(QVBoxLayout):
    """The layout of a page's scrolled content: it tells the scroll area it has no
    height-for-width, so the area sizes the content from its size hints only.

    A word-wrapped label (height-for-width) in a resizable scroll area makes
    QScrollArea::eventFilter resize the content from inside its own resize event; where
    the height it asks for changes with the scroll bars (a tab switch on the Compare page
    was enough), that recursion never ended and Qt died of a stack overflow (issue 26,
    1). The labels still wrap: the layout itself lays its items out by their
    height-for-width as before.
    """

    _probing = False  # True while minimumSize() asks the box layout for its hfw height

    def hasHeightForWidth(self) -> bool:  # noqa: N802 (Qt's name)
        return self._probing

    def minimumSize(self) -> QSize:  # noqa: N802 (Qt's name)
        """At least the height its items need at the width it has now (the word-wrapped
        labels' lines, asked once, not from inside the area's resize): the area scrolls
        instead of squashing them."""
        base = super().minimumSize()
        width = self.geometry().width()
        if width <= 0 or self._probing:
            return base
        self._probing = True
        try:
            need = self.heightForWidth(width)
        finally:
            self._probing = False
        return QSize(base.width(), max(base.height(), need))


class ImageView(QGraphicsView):
    """Shows one image; mouse wheel zooms around the cursor, dragging pans, double-click fits.

    ``set_image`` keeps the current zoom unless ``fit=True``; ``add_rect`` draws overlay
    rectangles in image pixel coordinates (used for aperture footprints).
    """

    def __init__(self, parent=None, *, placeholder: str = ""):
        super().__init__(parent)
        self.setScene(QGraphicsScene(self))
        self._pixmap_item = QGraphicsPixmapItem()
        self._pixmap_item.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
        self.scene().addItem(self._pixmap_item)
        self._overlays: list = []
        self._placeholder = self.scene().addText(placeholder)
        self._placeholder.setDefaultTextColor(QColor("#888"))
        self.setDragMode(QGraphicsView.DragMode.ScrollHandDrag)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
        self.setBackgroundBrush(QBrush(QColor("#202020")))
        self.setMinimumSize(160, 120)
        self.has_image = False
        self.image_shape: tuple[int, int] | None = None

    def set_placeholder(self, text: str) -> None:
        self._placeholder.setPlainText(text)
        if not self.has_image:
            self._show_placeholder()

    def _show_placeholder(self) -> None:
        """The placeholder at the font's own size, in the middle: the zoom of the last
        image must not make it huge or tiny (issue 26, 7)."""
        self.resetTransform()
        self._placeholder.setVisible(True)
        self.scene().setSceneRect(self._placeholder.boundingRect())
        self.centerOn(self._placeholder)

    def set_image(self, image: np.ndarray | None, *, fit: bool = False) -> None:
        if image is None:
            self._pixmap_item.setPixmap(QPixmap())
            self.has_image = False
            self.image_shape = None
            self.clear_overlays()
            self._show_placeholder()
            return
        first = not self.has_image or self.image_shape != tuple(np.shape(image)[:2])
        self._pixmap_item.setPixmap(QPixmap.fromImage(array_to_qimage(image)))
        self.has_image = True
        self.image_shape = tuple(np.shape(image)[:2])
        self._placeholder.setVisible(False)
        self.scene().setSceneRect(QRectF(self._pixmap_item.pixmap().rect()))
        if fit or first:
            self.fit()

    def fit(self) -> None:
        """Fit the image in the view; it stays fitted on resizes until the user zooms."""
        self._auto_fit = True
        if self.has_image:
            self.fitInView(self._pixmap_item, Qt.AspectRatioMode.KeepAspectRatio)

    @property
    def zoom(self) -> float:
        return self.transform().m11()

    def zoom_to(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """Show the region (fractions of the image width/height, y down) as large as fits."""
        if not self.has_image:
            return
        r = self._pixmap_item.boundingRect()
        self._auto_fit = False
        self.fitInView(
            QRectF(r.width() * x0, r.height() * y0, r.width() * (x1 - x0), r.height() * (y1 - y0)),
            Qt.AspectRatioMode.KeepAspectRatio,
        )

    def visible_fraction(self) -> tuple[float, float, float, float] | None:
        """The part of the image in view as (x0, y0, x1, y1) fractions (y down), or ``None``
        when the whole image is visible."""
        if not self.has_image:
            return None
        r = self._pixmap_item.boundingRect()
        seen = self.mapToScene(self.viewport().rect()).boundingRect().intersected(r)
        if seen.isEmpty():
            return None
        x0, x1 = seen.left() / r.width(), seen.right() / r.width()
        y0, y1 = seen.top() / r.height(), seen.bottom() / r.height()
        x0, y0 = max(0.0, x0), max(0.0, y0)
        x1, y1 = min(1.0, x1), min(1.0, y1)
        if x0 <= 0.005 and y0 <= 0.005 and x1 >= 0.995 and y1 >= 0.995:
            return None
        return (x0, y0, x1, y1)

    def wheelEvent(self, event):  # noqa: N802 (Qt name)
        factor = 1.25 if event.angleDelta().y() > 0 else 0.8
        self._auto_fit = False
        self.scale(factor, factor)

    def mouseDoubleClickEvent(self, event):  # noqa: N802
        self.fit()

    def resizeEvent(self, event):  # noqa: N802
        super().resizeEvent(event)
        if self.has_image and getattr(self, "_auto_fit", True):
            self.fit()

    def showEvent(self, event):  # noqa: N802
        """Shown after being laid out hidden: fit again (not tiny until double-clicked)."""
        super().showEvent(event)
        if self.has_image and getattr(self, "_auto_fit", True):
            self.fit()

    # -- overlays -----------------------------------------------------------------------
    def clear_overlays(self) -> None:
        for item in self._overlays:
            self.scene().removeItem(item)
        self._overlays.clear()

    def add_rect(
        self,
        x: float,
        y: float,
        w: float,
        h: float,
        colour: str,
        *,
        width: float = 1.0,
        fill_alpha: int = 0,
    ) -> QGraphicsRectItem:
        pen = QPen(QColor(colour))
        pen.setCosmetic(True)
        pen.setWidthF(width)
        item = self.scene().addRect(QRectF(x, y, w, h), pen)
        if fill_alpha:
            c = QColor(colour)
            c.setAlpha(fill_alpha)
            item.setBrush(QBrush(c))
        self._overlays.append(item)
        return item


class PathField(QWidget):
    """A line edit with a Browse button that also accepts a dropped file."""

    changed = Signal(str)
    dropped = Signal(list)  # all dropped paths (so a pair dropped at once can be split)
    submitted = Signal()  # Enter in the field

    def __init__(
        self,
        caption: str,
        file_filter: str,
        parent=None,
        *,
        settings=None,
        settings_key: str = "",
        directory: bool = False,
    ):
        super().__init__(parent)
        self.directory = directory
        self.caption = caption
        self.file_filter = file_filter
        self.settings = settings
        self.settings_key = settings_key
        lay = QHBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.edit = QLineEdit()
        self.edit.setPlaceholderText("drop a file here or browse…")
        self.edit.setAcceptDrops(False)
        self.button = QPushButton("Browse…")
        lay.addWidget(self.edit, 1)
        lay.addWidget(self.button)
        self.setAcceptDrops(True)
        self.drop_sets_text = True  # False: only ``dropped`` is emitted (the owner decides)
        #: The session's data folder, asked when nothing was browsed here yet (a callable)
        self.fallback_dir = None
        self.button.clicked.connect(self.browse)
        self.edit.editingFinished.connect(lambda: self.changed.emit(self.text()))
        self.edit.returnPressed.connect(self.submitted.emit)

    def text(self) -> str:
        return self.edit.text().strip()

    def set_text(self, text: str) -> None:
        self.edit.setText(str(text) if text else "")
        self.changed.emit(self.text())

    def start_dir(self) -> str:
        """Where the dialog opens: at this field's file, else the last folder used here,
        else the data folder, else the home folder — never the working directory (a
        source checkout under ``make run``)."""
        if self.text():
            return self.text()
        saved = self.settings or {}
        session = self.fallback_dir() if self.fallback_dir is not None else None
        for folder in (
            saved.get("dirs/" + self.settings_key, ""),
            session,
            saved.get("data/dir", ""),
        ):
            if folder and Path(folder).is_dir():
                return str(folder)
        return str(Path.home())

    def browse(self) -> None:
        start = self.start_dir()
        if self.directory:
            path = QFileDialog.getExistingDirectory(self, self.caption, start)
        else:
            path, _ = QFileDialog.getOpenFileName(self, self.caption, start, self.file_filter)
        if path:
            if self.settings is not None:
                self.settings.set("dirs/" + self.settings_key, str(Path(path).parent))
            self.set_text(path)

    def dragEnterEvent(self, event):  # noqa: N802
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event):  # noqa: N802
        paths = [u.toLocalFile() for u in event.mimeData().urls() if u.isLocalFile()]
        if not paths:
            return
        event.acceptProposedAction()
        if len(paths) == 1 and self.drop_sets_text:
            self.set_text(paths[0])
        self.dropped.emit(paths)


class _FocusWheel:
    """Mixin: the wheel changes the value only when the box has focus; otherwise the
    event goes to the parent (the page scrolls instead)."""

    def _init_focus(self) -> None:
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)

    def wheelEvent(self, event):  # noqa: N802 (Qt name)
        if self.hasFocus():
            super().wheelEvent(event)
        else:
            event.ignore()


class DoubleSpinBox(_FocusWheel, QDoubleSpinBox):
    def __init__(self, parent=None):
        super().__init__(parent)
        self._init_focus()


class SpinBox(_FocusWheel, QSpinBox):
    def __init__(self, parent=None):
        super().__init__(parent)
        self._init_focus()


class ComboBox(_FocusWheel, QComboBox):
    def __init__(self, parent=None):
        super().__init__(parent)
        self._init_focus()


def double_spin(
    name: str,
    lo: float,
    hi: float,
    value: float,
    *,
    decimals: int = 2,
    step: float = 1.0,
    suffix: str = "",
) -> DoubleSpinBox:
    """A named spin box that reports a value only when editing is done (no keyboard
    tracking, so expensive validation does not run on every keystroke) and ignores the
    wheel unless it has focus."""
    s = DoubleSpinBox()
    s.setObjectName(name)
    s.setRange(lo, hi)
    s.setDecimals(decimals)
    s.setSingleStep(step)
    s.setValue(value)
    s.setSuffix(suffix)
    s.setKeyboardTracking(False)
    return s


def int_spin(name: str, lo: int, hi: int, value: int, *, suffix: str = "") -> SpinBox:
    """A named integer spin box (wheel only with focus)."""
    s = SpinBox()
    s.setObjectName(name)
    s.setRange(lo, hi)
    s.setValue(value)
    if suffix:
        s.setSuffix(suffix)
    return s


def combo(name: str, items) -> ComboBox:
    """A named drop-down of (label, data) pairs (wheel only with focus)."""
    c = ComboBox()
    c.setObjectName(name)
    for label, data in items:
        c.addItem(label, data)
    return c


#: the state as the older message kinds (info, warn, error, plain) for the style and tests
STATE_KINDS = {"idle": "warn", "running": "plain", "done": "info", "error": "error"}
STATE_COLOURS = {"idle": "#b80", "running": "palette(text)", "done": "#2a6", "error": "#c33"}


class StatusBanner(QLabel):
    """Page ``page``'s own state in the one status model (the page's banner).

    It holds the text the status bar shows for the page's last status (``text()``),
    coloured by state, but is shown only while the status bar says something else (another
    page's job, a later one): one line is never shown twice, one above the other, and a
    page keeps telling how its last job ended after the bar has moved on (the time it
    happened in the tooltip)."""

    def __init__(self, model: SessionModel, page: str, parent=None):
        super().__init__(parent)
        self.page = page
        self.model = model
        self.setObjectName(f"{page}_status")
        self.setWordWrap(True)
        self.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.state = "idle"
        self.status: Status | None = None
        self.setVisible(False)
        model.on("status", self.show_status)

    def show_status(self, status: Status) -> None:
        if status.page == self.page:
            self.status = status
            self.state = status.state
            self.setStyleSheet(f"color: {STATE_COLOURS.get(status.state, 'palette(text)')};")
            self.setText(status.text())
            self.setProperty("state", status.state)
            self.setProperty("kind", STATE_KINDS.get(status.state, "plain"))
            stamp = time.strftime("%H:%M:%S", time.localtime(status.time))
            self.setToolTip(f"{stamp} {status.text()}")
        self.setVisible(self.duplicate() is False)

    def duplicate(self) -> bool | None:
        """Whether the status bar shows this banner's status now (None: nothing to show)."""
        if self.status is None:
            return None
        return self.model.shown_status() is self.status


class ElidedLabel(QLabel):
    """A one-line label that shortens its text at a word boundary to fit (full text in
    the tooltip): the status bar never cuts a word."""

    def __init__(self, text: str = "", parent=None):
        super().__init__(parent)
        self.full_text = ""
        self.setMinimumWidth(40)
        self.set_full_text(text)

    def set_full_text(self, text: str) -> None:
        self.full_text = text
        self.setToolTip(text)
        self._elide()

    def resizeEvent(self, event):  # noqa: N802
        super().resizeEvent(event)
        self._elide()

    def _elide(self) -> None:
        fm = self.fontMetrics()
        width = max(10, self.width() - 4)
        self.setText(elide_words(self.full_text, lambda t: fm.horizontalAdvance(t) <= width))


def card_label(text: str = "") -> QLabel:
    lab = QLabel(text)
    lab.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    lab.setWordWrap(True)
    return lab


def error_label() -> QLabel:
    """A label for error/status messages (red text, selectable, wraps)."""
    lab = QLabel()
    lab.setWordWrap(True)
    lab.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
    lab.setObjectName("status")
    return lab


def set_status(label: QLabel, text: str, kind: str = "info") -> None:
    """A page-local message (validation, plan) in ``label``, coloured by ``kind``."""
    colours = {"info": "#2a6", "error": "#c33", "warn": "#b80", "plain": "palette(text)"}
    label.setStyleSheet(f"color: {colours.get(kind, colours['plain'])};")
    label.setText(text)
    label.setProperty("kind", kind)


class FocusPlot(QWidget):
    """Sharpness against distance: the autofocus samples as a curve (z in mm along x,
    the metric scaled to its range along y) and the chosen distance as a vertical line."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setMinimumSize(180, 120)
        self.distances_m: list[float] = []
        self.values: list[float] = []
        self.chosen_m: float | None = None

    def set_curve(self, distances_m, values, chosen_m: float | None) -> None:
        pairs = sorted(zip(map(float, distances_m), map(float, values), strict=True))
        self.distances_m = [d for d, _ in pairs]
        self.values = [v for _, v in pairs]
        self.chosen_m = chosen_m
        self.update()

    def paintEvent(self, event):  # noqa: N802
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing)
        r = self.rect().adjusted(8, 8, -8, -22)
        p.fillRect(self.rect(), QColor("#fafafa"))
        p.setPen(QPen(QColor("#999")))
        p.drawRect(r)
        if len(self.distances_m) < 2:
            p.drawText(r, Qt.AlignmentFlag.AlignCenter, "sharpness vs distance")
            return
        z0, z1 = self.distances_m[0], self.distances_m[-1]
        v0, v1 = min(self.values), max(self.values)
        span_z, span_v = (z1 - z0) or 1.0, (v1 - v0) or 1.0

        def pt(z, v):
            x = r.left() + (z - z0) / span_z * r.width()
            y = r.bottom() - (v - v0) / span_v * r.height()
            return x, y

        pen = QPen(QColor("#2a6"))
        pen.setWidthF(1.5)
        p.setPen(pen)
        pts = [pt(z, v) for z, v in zip(self.distances_m, self.values, strict=True)]
        for (xa, ya), (xb, yb) in zip(pts, pts[1:], strict=False):
            p.drawLine(int(xa), int(ya), int(xb), int(yb))
        for x, y in pts:
            p.drawEllipse(int(x) - 2, int(y) - 2, 4, 4)
        if self.chosen_m is not None:
            x, _ = pt(self.chosen_m, v0)
            p.setPen(QPen(QColor("#c33")))
            p.drawLine(int(x), r.top(), int(x), r.bottom())
        p.setPen(QPen(QColor("#333")))
        p.drawText(r.left(), self.height() - 6, f"{z0 * 1e3:.4g} mm")
        right = f"{z1 * 1e3:.4g} mm"
        p.drawText(r.right() - p.fontMetrics().horizontalAdvance(right), self.height() - 6, right)
