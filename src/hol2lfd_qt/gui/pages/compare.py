"""Compare page: original versus decoded holograms at the JPEG Pleno CTC viewpoints.

Pick a CTC hologram (its cfg values and viewpoints), the original file and decoded files
(or a folder of rate points; rates are read from ``..._<rate>bpp`` names and can be
edited), then Compare: the work runs as a generator in a worker
(:func:`hol2lfd_qt.ctc.compare.compare_files`) with progress and Cancel. Then: both views
side by side at any CTC viewpoint, Blink (one view alternating original / decoded) and
Difference (|original − decoded| × gain), the metrics table (means over views per colour
and the hologram-plane metrics) and the RD plot (matplotlib's Qt canvas). docs/ctc.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import (
    QComboBox,
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QSplitter,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from hol2lfd_qt.ctc import compare as ctc_compare
from hol2lfd_qt.ctc import list_holograms, load_hologram
from hol2lfd_qt.ctc.files import expand_paths
from hol2lfd_qt.ctc.rdplot import rd_figure, save_rd_plot
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.pages.compare_tables import DecodedTable, MetricsTable
from hol2lfd_qt.gui.widgets import ImageView, PathField, combo, double_spin
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.progress import CancelToken

HOLO_FILTER = "Holograms (*_real.exr *.npy *.npz *.mat);;All files (*)"
BLINK_MS = 500


class ComparePage(Page):
    key = "compare"
    title = "Compare"

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        self.ctc = None
        self.result = None
        self.worker: Job | None = None
        self._blink_on_decoded = False
        self.left_source = self.right_source = ""  # what the two views show
        lay = self.scroll_layout()
        lay.addLayout(self._inputs())
        lay.addLayout(self._run_row())
        self.tabs = QTabWidget()
        self.tabs.addTab(self._views_tab(), "Views")
        self.tabs.addTab(self._table_tab(), "Metrics")
        self.tabs.addTab(self._plot_tab(), "RD plot")
        lay.addWidget(self.tabs, 1)
        self.blink_timer = QTimer(self)
        self.blink_timer.setInterval(BLINK_MS)
        self.blink_timer.timeout.connect(self.blink_tick)
        self.choose_hologram(self.holo_combo.currentText())
        self.model.on("data_dir", lambda _folder: self.suggest_original())
        self._update_buttons()

    # -- building -----------------------------------------------------------------------
    def _inputs(self) -> QGridLayout:
        g = QGridLayout()
        g.addWidget(QLabel("CTC hologram:"), 0, 0)
        self.holo_combo = combo("ctc_hologram", [(n, n) for n in list_holograms()])
        self.holo_combo.setCurrentText(
            self.settings.get("compare/hologram", "dices16k") or "dices16k"
        )
        self.holo_combo.currentTextChanged.connect(self.choose_hologram)
        self.holo_file_button = QPushButton("Open CTC file…")
        self.holo_file_button.clicked.connect(self.open_ctc_file)
        self.views_combo = combo("ctc_views", [(n, n) for n in ("objective", "subjective")])
        self.holo_info = QLabel("")
        self.holo_info.setWordWrap(True)
        row = QHBoxLayout()
        for w in (self.holo_combo, self.holo_file_button, QLabel("views:"), self.views_combo):
            row.addWidget(w)
        row.addStretch(1)
        g.addLayout(row, 0, 1)
        g.addWidget(self.holo_info, 1, 1)  # its own row: one line at 800 × 600
        g.addWidget(QLabel("Original:"), 2, 0)
        self.original = PathField(
            "Original hologram", HOLO_FILTER, settings=self.settings, settings_key="compare"
        )
        self.original.setObjectName("compare_original")
        self.original.fallback_dir = lambda: self.model.data_dir
        self.original.changed.connect(lambda _t: self._update_buttons())
        g.addWidget(self.original, 2, 1)
        g.addWidget(QLabel("Decoded:"), 3, 0, Qt.AlignmentFlag.AlignTop)
        g.addLayout(self._decoded_box(), 3, 1)
        return g

    def _decoded_box(self) -> QHBoxLayout:
        box = QHBoxLayout()
        self.decoded = DecodedTable()
        box.addWidget(self.decoded, 1)
        col = QVBoxLayout()
        self.add_files_button = QPushButton("Add files…")
        self.add_folder_button = QPushButton("Add folder…")
        self.remove_button = QPushButton("Remove")
        self.add_files_button.clicked.connect(self.add_files)
        self.add_folder_button.clicked.connect(self.add_folder)
        self.remove_button.clicked.connect(self.remove_selected)
        for b in (self.add_files_button, self.add_folder_button, self.remove_button):
            col.addWidget(b)
        col.addStretch(1)
        box.addLayout(col)
        return box

    def _run_row(self) -> QHBoxLayout:
        row = QHBoxLayout()
        self.compare_button = QPushButton("Compare")
        self.compare_button.setObjectName("compare_run")
        self.compare_button.clicked.connect(self.run)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setObjectName("compare_cancel")
        self.cancel_button.clicked.connect(self.cancel)
        self.progress_bar = QProgressBar()
        self.progress_bar.setRange(0, 1000)
        self.save_csv_button = QPushButton("Save CSV…")
        self.save_json_button = QPushButton("Save JSON…")
        self.save_plot_button = QPushButton("Save plot…")
        self.save_csv_button.clicked.connect(lambda: self.save("csv"))
        self.save_json_button.clicked.connect(lambda: self.save("json"))
        self.save_plot_button.clicked.connect(lambda: self.save("png"))
        row.addWidget(self.compare_button)
        row.addWidget(self.cancel_button)
        row.addWidget(self.progress_bar, 1)
        for b in (self.save_csv_button, self.save_json_button, self.save_plot_button):
            row.addWidget(b)
        return row

    def _views_tab(self) -> QWidget:
        w = QWidget()
        lay = QVBoxLayout(w)
        row = QHBoxLayout()
        self.viewpoint_combo = QComboBox()
        self.viewpoint_combo.setObjectName("compare_viewpoint")
        self.decoded_combo = QComboBox()
        self.decoded_combo.setObjectName("compare_decoded_choice")
        for cb in (self.viewpoint_combo, self.decoded_combo):  # 800 × 600: no sideways scroll
            cb.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
            cb.setMinimumContentsLength(8)
            cb.setMaximumWidth(340)  # wider than its content needs only up to this
            cb.currentTextChanged.connect(cb.setToolTip)  # the whole name
        self.mode_combo = combo("compare_mode", [(n, n) for n in ("side by side", "difference")])
        self.gain = double_spin("compare_gain", 1, 1000, 10, decimals=0)
        self.blink_button = QPushButton("Blink")
        self.blink_button.setCheckable(True)
        self.blink_button.toggled.connect(self.set_blink)
        for lab, wid in (("viewpoint:", self.viewpoint_combo), ("decoded:", self.decoded_combo)):
            row.addWidget(QLabel(lab))
            row.addWidget(wid, 2)
        row.addStretch(1)
        lay.addLayout(row)
        row2 = QHBoxLayout()  # a row of their own: the two names fit at 800 × 600
        for lab, wid in (("", self.mode_combo), ("gain:", self.gain), ("", self.blink_button)):
            if lab:
                row2.addWidget(QLabel(lab))
            row2.addWidget(wid)
        row2.addStretch(1)
        lay.addLayout(row2)
        split = QSplitter()
        self.left_view = ImageView(placeholder="original")
        self.right_view = ImageView(placeholder="decoded")
        split.addWidget(self.left_view)
        split.addWidget(self.right_view)
        split.setChildrenCollapsible(False)
        split.setSizes([1000, 1000])  # equal halves
        lay.addWidget(split, 1)
        self.view_metrics = QLabel("")
        self.view_metrics.setObjectName("compare_view_metrics")
        self.view_metrics.setWordWrap(True)
        lay.addWidget(self.view_metrics)
        for sig in (self.viewpoint_combo.currentIndexChanged, self.decoded_combo.currentIndexChanged,
                    self.mode_combo.currentIndexChanged, self.gain.valueChanged):  # fmt: skip
            sig.connect(lambda *_a: self.show_views())
        return w

    def _table_tab(self) -> QWidget:
        self.table = MetricsTable()
        return self.table

    def _plot_tab(self) -> QWidget:
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
        from matplotlib.figure import Figure

        self.figure = Figure(figsize=(8, 5), dpi=90)
        self.canvas = FigureCanvasQTAgg(self.figure)
        self.canvas.setObjectName("compare_rd_canvas")
        self.canvas.setMinimumHeight(260)
        return self.canvas

    # -- inputs -------------------------------------------------------------------------
    def choose_hologram(self, name_or_path: str) -> None:
        if not name_or_path:
            return
        try:
            self.ctc = load_hologram(name_or_path)
        except Hol2LFDError as err:
            self.ctc = None
            self.report_error("CTC hologram", err)
        self._show_hologram_info()
        self.suggest_original()
        self._update_buttons()

    def suggest_original(self) -> None:
        """An empty Original field gets the CTC hologram's file from the session's data
        folder (the Batch page's setting), when it is there."""
        folder = self.model.data_dir
        if self.ctc is None or folder is None or self.original.text():
            return
        for name in (*self.ctc.files[:1], self.ctc.mat_file):
            if name and (Path(folder) / name).is_file():
                self.original.set_text(str(Path(folder) / name))
                self.log(f"compare: original {name} found in the data folder {folder}")
                return

    def _start_dir(self) -> str:
        """Where the file dialogs open: beside the original, else the data folder."""
        if self.original.text():
            return str(Path(self.original.text()).parent)
        return str(self.model.data_dir or "")

    def _show_hologram_info(self) -> None:
        h = self.ctc
        if h is None:
            self.holo_info.setText("")
            return
        why = h.unsupported()
        text = (f"{h.title}: cfg {h.cfg_name}, {h.config.method}, {len(h.objective_views())} "
                f"objective views, {h.ncolors} colour(s)")  # fmt: skip
        self.holo_info.setText(text + (f" — not renderable here: needs {why}" if why else ""))

    def open_ctc_file(self) -> None:
        start = str(self.start_dir("ctc"))
        path, _ = QFileDialog.getOpenFileName(self, "CTC hologram file", start, "TOML (*.toml)")
        if not path:
            return
        self.remember_dir("ctc", path)
        if self.holo_combo.findText(path) < 0:
            self.holo_combo.addItem(path, path)
        self.holo_combo.setCurrentText(path)  # loads it through currentTextChanged
        if self.ctc is None or self.ctc.path != Path(path):
            self.choose_hologram(path)

    def add_files(self) -> None:
        paths, _ = QFileDialog.getOpenFileNames(
            self, "Decoded holograms", self._start_dir(), HOLO_FILTER
        )
        self._add([Path(p) for p in paths])

    def add_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Folder of rate points", self._start_dir())
        if folder:
            try:
                self._add(expand_paths([Path(folder)]))
            except (Hol2LFDError, OSError) as err:
                self.report_error("add folder", err)

    def _add(self, paths: list[Path]) -> None:
        self.decoded.add(paths)
        self._update_buttons()

    def remove_selected(self) -> None:
        self.decoded.remove_selected()
        self._update_buttons()

    def decoded_specs(self) -> list[tuple[str, float | None, str]]:
        """The decoded rows as (path, rate or None, codec) (:meth:`DecodedTable.specs`)."""
        return self.decoded.specs()

    def _update_buttons(self) -> None:
        running = self.worker is not None
        ready = self.ctc is not None and bool(self.original.text()) and self.decoded.rowCount() > 0
        self.compare_button.setEnabled(ready and not running)
        self.cancel_button.setEnabled(running)
        have = self.result is not None
        for b in (self.save_csv_button, self.save_json_button):
            b.setEnabled(have and not running)
        self.save_plot_button.setEnabled(have and not running and bool(self.result.curves()))
        self.blink_button.setEnabled(have)

    # -- work ---------------------------------------------------------------------------
    def run(self) -> None:
        if self.worker is not None or self.ctc is None:
            return
        try:
            specs = self.decoded_specs()
        except Hol2LFDError as err:
            self.report_error("compare", err)
            return
        self.set_blink(False)
        self.worker = make_job(
            ctc_compare.compare_files,
            self.ctc,
            self.original.text(),
            specs,
            subjective=self.views_combo.currentText() == "subjective",
            keep_images=True,
            cancel=CancelToken(),
            name="ctc compare",
        )
        self.begin("compare", f"{self.ctc.name}: {len(specs)} decoded hologram(s)")
        self.progress_bar.setValue(0)
        self.start_worker(self.worker, progress=self._progress, result=self._done,
                          error=self._error, cancelled=self._cancelled, done=self._finished)  # fmt: skip
        self._update_buttons()

    def cancel(self) -> None:
        if self.worker is not None:
            self.worker.cancel()
            self.progress("compare", None, "cancelling (stops at the next FFT step)…")

    def _progress(self, ev) -> None:
        if ev.total:
            self.progress_bar.setValue(int(1000 * ev.done / ev.total))
            self.progress("compare", ev.done / ev.total, ev.message)

    def _done(self, result) -> None:
        self.result = result
        self.finish("compare", f"{len(result.decoded)} decoded hologram(s) rated")
        self._fill_choices()
        self._fill_table()
        self.draw_plot()
        self.show_views()

    def _error(self, err) -> None:
        self.report_error("compare", err)

    def _cancelled(self) -> None:
        self.stopped("compare", "cancelled; earlier results kept" if self.result else "cancelled")

    def _finished(self) -> None:
        self.worker = None
        self._update_buttons()

    # -- results ------------------------------------------------------------------------
    def _fill_choices(self) -> None:
        r = self.result
        for cb, items in ((self.viewpoint_combo, [v.label() for v in r.viewpoints]),
                          (self.decoded_combo, [d.label for d in r.decoded])):  # fmt: skip
            cb.blockSignals(True)
            cb.clear()
            cb.addItems(items)
            cb.blockSignals(False)

    def _fill_table(self) -> None:
        self.table.fill(self.result)

    def draw_plot(self) -> None:
        curves = self.result.curves() if self.result is not None else {}
        if curves:
            rd_figure(curves, self.result.colours, figure=self.figure, title=self.ctc.title)
            self.figure.set_layout_engine("tight")  # laid out again at every size (800 × 600)
        else:
            self.figure.clear()
            self.figure.text(0.5, 0.5, "no rates: give each decoded file a rate", ha="center")
        self.canvas.draw_idle()

    def current_images(self):
        """(original, decoded) uint16 images at the chosen viewpoint, or (None, None)."""
        r = self.result
        vi, di = self.viewpoint_combo.currentIndex(), self.decoded_combo.currentIndex()
        if r is None or vi < 0 or di < 0 or r.original is None:
            return None, None
        return r.original.views[vi].image, r.decoded[di].render.views[vi].image

    def difference_image(self) -> np.ndarray | None:
        """|original − decoded| × gain as float [0, 1] (H, W, C)."""
        a, b = self.current_images()
        if a is None:
            return None
        d = np.abs(a.astype(np.float32) - b.astype(np.float32)) * (self.gain.value() / 65535.0)
        return np.clip(d, 0.0, 1.0)

    def show_views(self) -> None:
        a, b = self.current_images()
        if a is None:
            return
        blink = self.blink_button.isChecked() and self._blink_on_decoded
        self.left_source = "decoded" if blink else "original"
        self.left_view.set_image(b if blink else a)
        diff = self.mode_combo.currentIndex() == 1
        self.right_source = "difference" if diff else "decoded"
        self.right_view.set_image(self.difference_image() if diff else b)
        vi, di = self.viewpoint_combo.currentIndex(), self.decoded_combo.currentIndex()
        m = self.result.decoded[di].views[vi]
        parts = [f"{c}: PSNR {m['psnr'][k]:.2f} dB, SSIM {m['ssim'][k]:.4f}, VIFp {m['vifp'][k]:.4f}"
                 for k, c in enumerate(self.result.colours)]  # fmt: skip
        self.view_metrics.setText("this view — " + "; ".join(parts))

    def set_blink(self, on: bool) -> None:
        if self.blink_button.isChecked() != on:
            self.blink_button.setChecked(on)  # re-enters through toggled
            return
        self._blink_on_decoded = False
        if on:
            self.blink_timer.start()
        else:
            self.blink_timer.stop()
        self.show_views()

    def blink_tick(self) -> None:
        """Swap the left view between original and decoded."""
        self._blink_on_decoded = not self._blink_on_decoded
        self.show_views()

    def save(self, kind: str) -> None:
        if self.result is None:
            return
        filt = {"csv": "CSV (*.csv)", "json": "JSON (*.json)", "png": "PNG (*.png);;SVG (*.svg)"}[
            kind
        ]
        start = str(self.start_dir("compare") / f"ctc_compare.{kind}")
        path, _ = QFileDialog.getSaveFileName(self, f"Save {kind.upper()}", start, filt)
        if not path:
            return
        self.remember_dir("compare", path)
        try:
            if kind == "csv":
                write_text(path, self.result.to_csv())
            elif kind == "json":
                write_text(path, self.result.to_json())
            else:
                save_rd_plot(path, self.result.curves(), self.result.colours, title=self.ctc.title)
        except OSError as err:
            self.report_error(f"save {kind}", err)
            return
        self.finish("compare", f"saved {path}")  # the status bar confirms it, and the Log

    def save_settings(self) -> None:
        self.settings.set("compare/hologram", self.holo_combo.currentText())
