"""The Display page's parts: the device list, the calibration table, and the pair of
pictures of what the display shows (the last quilt sent, the native panel image)."""

from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import (
    QAbstractItemView,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QTableWidget,
    QTableWidgetItem,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
)

from hol2lfd_qt.gui.widgets import ImageView
from hol2lfd_qt.lgp.models import calibration_lines, calibration_rows, recognise

THUMB_SIDE = 480


def thumbnail(image: np.ndarray, side: int = THUMB_SIDE) -> np.ndarray:
    """``image`` shrunk by striding: its longer side at most ``side`` pixels."""
    step = max(1, -(-max(image.shape[:2]) // side))
    return np.ascontiguousarray(image[::step, ::step])


class CalibrationTable(QTableWidget):
    """The calibration as a read-only table: visual.json field, value, what it means."""

    def __init__(self, parent=None):
        super().__init__(0, 3, parent)
        self.setObjectName("calibration")
        self.setHorizontalHeaderLabels(["Field", "Value", "Meaning"])
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.verticalHeader().setVisible(False)
        header = self.horizontalHeader()
        header.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.ResizeToContents)
        header.setStretchLastSection(True)
        self._lines: list[str] = []

    def show_calibration(self, cal, heading: str = "") -> None:
        """Fill the table from ``cal`` (``heading``: a first line saying where it is from)."""
        rows = calibration_rows(cal)
        if heading:
            rows.insert(0, ("(source)", heading, ""))
        self.setRowCount(len(rows))
        for r, row in enumerate(rows):
            for c, text in enumerate(row):
                self.setItem(r, c, QTableWidgetItem(text))
        self._lines = ([heading] if heading else []) + calibration_lines(cal)

    def wheelEvent(self, event):  # noqa: N802 (Qt's name)
        """The wheel scrolls the page unless the table has the focus (a click in it)."""
        if not self.hasFocus():
            event.ignore()
            return
        super().wheelEvent(event)

    def show_note(self, text: str) -> None:
        """One row of explanation instead of a calibration."""
        self.setRowCount(1)
        self.setItem(0, 0, QTableWidgetItem("(none)"))
        self.setItem(0, 1, QTableWidgetItem(text))
        self._lines = [text]

    def clear(self) -> None:
        self.setRowCount(0)
        self._lines = []

    def toPlainText(self) -> str:  # noqa: N802 - the text-edit name callers know
        """The table as ``key: value`` lines."""
        return "\n".join(self._lines)


class DeviceList(QTreeWidget):
    """The devices: the connected display first, then those discovery found."""

    COLUMNS = ["Device", "State", "hwid / serial", "Transport", "Address", "Model"]

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("devices")
        self.setHeaderLabels(self.COLUMNS)
        self.setRootIsDecorated(False)

    def show_devices(self, connected, devices=()) -> None:
        """List ``connected`` (a DisplayInfo or None) and the discovered ``devices``."""
        self.clear()
        if connected is not None:
            info = connected
            QTreeWidgetItem(self, [f"{info.name or info.transport} (connected)", info.state,
                                   info.hwid or "—", info.transport, info.address or "—",
                                   info.model or "—"])  # fmt: skip
        for d in devices or []:
            where = (
                str(d.path)
                if d.path is not None
                else (f"bus {d.bus} address {d.address}" if d.bus is not None else "—")
            )
            serial = d.calibration.serial if d.calibration is not None else ""
            model = recognise(None, serial, d.serial or "", d.hwid or "")  # the unit's first
            item = QTreeWidgetItem(self, [d.name or "Looking Glass", d.state,
                                          d.hwid or d.serial or "—", d.kind, where,
                                          model.key if model else "—"])  # fmt: skip
            if d.message:
                for i in range(self.columnCount()):
                    item.setToolTip(i, d.message)
        for i in range(self.columnCount()):
            self.resizeColumnToContents(i)


class ShownImages(QGroupBox):
    """What the display shows: the last quilt sent and the native panel image it becomes
    (``sent_view``, ``native_view``)."""

    def __init__(self, parent=None):
        super().__init__("What the display shows", parent)
        row = QHBoxLayout(self)
        for attr, title, hint in (
            ("sent_view", "Last quilt sent", "nothing sent yet"),
            ("native_view", "Native panel image (interleaved)", "send a quilt to see it"),
        ):
            col = QVBoxLayout()
            col.addWidget(QLabel(title))
            view = ImageView(placeholder=hint)
            view.setObjectName(attr)
            view.setMinimumSize(240, 240)
            setattr(self, attr, view)
            col.addWidget(view, 1)
            row.addLayout(col, 1)

    def show_sent(self, quilt: np.ndarray) -> None:
        self.sent_view.set_image(thumbnail(quilt), fit=True)

    def show_native(self, image: np.ndarray) -> None:
        self.native_view.set_image(thumbnail(image, 2 * THUMB_SIDE), fit=True)

    def clear(self) -> None:
        """Nothing shown (another display: what the last one showed is not on this one)."""
        self.sent_view.set_image(None)
        self.native_view.set_image(None)
