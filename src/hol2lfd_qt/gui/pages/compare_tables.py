"""The Compare page's tables and plot: the decoded files with their rates and codecs,
the metrics table (one row per decoded file and colour) and the RD plot.

The metrics table's columns are :data:`METRIC_COLUMNS` (header, how a cell is read from
a decoded result and a colour index): a new metric (e.g. a BD-rate) is one more entry.
"""

from __future__ import annotations

import math
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QTableWidget, QTableWidgetItem

from hol2lfd_qt.ctc.compare import Decoded, check_rates
from hol2lfd_qt.ctc.files import default_codecs, rate_from_name
from hol2lfd_qt.errors import ParameterError


def _rate(d, _k) -> str:
    return "" if d.rate_bpp is None else f"{d.rate_bpp:g}"


def _bd(key: str, spec: str):
    """A BD column: the decoded result's codec against the first codec
    (:func:`hol2lfd_qt.ctc.compare.annotate_bd`); empty for the first codec, without
    rates, or where the delta is refused."""

    def cell(d, k) -> str:
        bd = getattr(d, "bd", None)
        v = bd[key][k] if bd else None
        return "" if v is None else format(v, spec)

    return cell


#: (header, cell text of decoded result ``d`` for colour ``k``); the colour column is
#: filled by the table itself (the result's colour names)
METRIC_COLUMNS = (
    ("decoded", lambda d, _k: d.label),
    ("codec", lambda d, _k: d.codec),
    ("rate [bpp]", _rate),
    ("colour", None),
    ("PSNR [dB]", lambda d, k: f"{d.mean['psnr'][k]:.3f}"),
    ("SSIM", lambda d, k: f"{d.mean['ssim'][k]:.5f}"),
    ("VIFp", lambda d, k: f"{d.mean['vifp'][k]:.5f}"),
    ("holo SNR [dB]", lambda d, k: f"{d.hologram['snr_hol'][k]:.3f}"),
    ("holo SSIM", lambda d, k: f"{d.hologram['ssim_hol'][k]:.5f}"),
    ("BD-PSNR [dB]", _bd("psnr_db", "+.3f")),  # vs the first codec
    ("BD-rate [%]", _bd("rate_percent", "+.2f")),
)


class DecodedTable(QTableWidget):
    """The decoded files: name (the path behind it), rate [bpp] and codec, both editable."""

    def __init__(self, parent=None):
        super().__init__(0, 3, parent)
        self.setObjectName("compare_decoded")
        self.setHorizontalHeaderLabels(["file", "rate [bpp]", "codec"])
        header = self.horizontalHeader()
        header.setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(2, QHeaderView.ResizeMode.ResizeToContents)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.setMaximumHeight(130)

    def add(self, paths: list[Path]) -> None:
        """Rows for ``paths``: rates read from ``..._<rate>bpp`` names, codecs guessed."""
        for p, codec in zip(paths, default_codecs(paths), strict=True):
            r = self.rowCount()
            self.insertRow(r)
            item = QTableWidgetItem(p.name)
            item.setData(Qt.ItemDataRole.UserRole, str(p))
            item.setToolTip(str(p))
            item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
            rate = rate_from_name(p.name)
            self.setItem(r, 0, item)
            self.setItem(r, 1, QTableWidgetItem("" if rate is None else f"{rate:g}"))
            self.setItem(r, 2, QTableWidgetItem(codec))

    def remove_selected(self) -> None:
        for r in sorted({i.row() for i in self.selectedIndexes()}, reverse=True):
            self.removeRow(r)

    def specs(self) -> list[tuple[str, float | None, str]]:
        """(path, rate or None, codec) of every row; a rate that is not a positive
        finite number raises ParameterError naming the row, as do two rows of one codec
        at one rate."""
        out = []
        for r in range(self.rowCount()):
            path = self.item(r, 0).data(Qt.ItemDataRole.UserRole)
            text = (self.item(r, 1).text() if self.item(r, 1) else "").strip()
            try:
                rate = float(text) if text else None
            except ValueError:
                rate = -1.0
            if rate is not None and not (rate > 0 and math.isfinite(rate)):
                raise ParameterError(
                    f"row {r + 1}: expected a positive rate, got {text!r}", field="rate"
                )
            codec = (self.item(r, 2).text() if self.item(r, 2) else "").strip()
            out.append((path, rate, codec or "decoded"))
        check_rates([Decoded(f"row {i + 1}", None, r, c) for i, (_p, r, c) in enumerate(out)])
        return out


class MetricsTable(QTableWidget):
    """The comparison's metrics: one row per decoded file and colour (:data:`METRIC_COLUMNS`)."""

    def __init__(self, parent=None):
        super().__init__(0, len(METRIC_COLUMNS), parent)
        self.setObjectName("compare_table")
        self.setHorizontalHeaderLabels([h for h, _f in METRIC_COLUMNS])
        self.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)

    def fill(self, result) -> None:
        rows = [(d, k, c) for d in result.decoded for k, c in enumerate(result.colours)]
        self.setRowCount(len(rows))
        for i, (d, k, col) in enumerate(rows):
            for j, (_h, cell) in enumerate(METRIC_COLUMNS):
                self.setItem(i, j, QTableWidgetItem(col if cell is None else cell(d, k)))
        self.resizeColumnsToContents()
