"""Quilt page: the session's quilts (each sweep and each SHT run is its own named item), the
selected one shown with a "look around" slider (virtual-lens view of the native image for
an eye at angle α), re-assembly at another size or fit, Save As with the item's own name
in the ``<name>_qs<cols>x<rows>a<aspect>`` convention."""

from __future__ import annotations

import time
from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QFileDialog,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QSplitter,
    QVBoxLayout,
)

from hol2lfd_qt.app import pipeline
from hol2lfd_qt.app.quilts import QuiltLayout, assemble, quilt_filename, save_quilt, view_for_angle
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui import display_jobs
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.widgets import ComboBox, ImageView, combo, int_spin
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.lgp.calibration import Calibration


def reassemble_item(item, layout, fit: str, cancel=None):
    """``item``'s views as a quilt of ``layout``: a sweep through the one sweep → quilt step
    (:func:`hol2lfd_qt.app.pipeline.quilt_from_sweep`), SHT views tile by tile."""
    if item.sweep is not None:
        return pipeline.quilt_from_sweep(item.sweep, layout, colour=item.colour, fit=fit)

    return assemble(item.views, layout, fit=fit)


class QuiltPage(Page):
    key = "quilt"
    title = "Quilt"
    saved = Signal(str)
    lens_shown = Signal(float)
    reassembled = Signal(object)

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        lay = self.scroll_layout()
        lay.addLayout(self._item_row())
        lay.addLayout(self._size_row())
        split = QSplitter(Qt.Orientation.Horizontal)
        self.view = ImageView(placeholder="no quilt yet")
        self.view.setObjectName("quilt_view")
        split.addWidget(self.view)
        split.addWidget(self._lens_box())
        split.setSizes([600, 400])
        lay.addWidget(split, 1)
        self._native = None
        self._native_key = None
        self._lens_worker: Job | None = None
        self._lens_pending: float | None = None
        self._lens_all: Job | None = None  # every view's picture, once per quilt
        self.lens_cache: dict[int, object] = {}  # view k -> its look-around picture
        self.lens_renders = 0
        self.lens_step_s: float | None = None  # time from a slider step to its picture
        self.lens_image = None
        self._connect()
        self._items_changed(self.model.quilts)
        self._quilt_changed(self.model.quilt)

    # -- building -------------------------------------------------------------------------
    def _item_row(self) -> QHBoxLayout:
        row = QHBoxLayout()
        row.addWidget(QLabel("Quilt:"))
        self.items = ComboBox()
        self.items.setObjectName("quilt_items")
        self.items.setToolTip("every quilt of this session: each sweep and each SHT run")
        self.items.setSizeAdjustPolicy(
            ComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon
        )
        self.items.setMinimumContentsLength(20)
        row.addWidget(self.items, 1)
        self.info = QLabel("no quilt yet: run a sweep")
        self.info.setObjectName("quilt_info")
        self.info.setWordWrap(True)
        row.addWidget(self.info, 2)
        return row

    def _size_row(self) -> QHBoxLayout:
        bar = QHBoxLayout()
        bar.addWidget(QLabel("Size:"))
        self.width_spin = int_spin("quilt_width", 16, 16384, 3360)
        self.height_spin = int_spin("quilt_height", 16, 16384, 3360)
        bar.addWidget(self.width_spin)
        bar.addWidget(QLabel("×"))
        bar.addWidget(self.height_spin)
        self.fit_combo = combo("quilt_fit", [("letterbox", "letterbox"), ("crop", "crop")])
        bar.addWidget(self.fit_combo)
        self.reassemble_button = QPushButton("Re-assemble")
        self.reassemble_button.setObjectName("reassemble")
        bar.addWidget(self.reassemble_button)
        bar.addStretch(1)
        self.save_button = QPushButton("Save As…")
        self.save_button.setObjectName("save_quilt")
        self.save_button.setToolTip("Save the quilt (Ctrl+S)")
        bar.addWidget(self.save_button)
        return bar

    def _lens_box(self) -> QGroupBox:
        lens_box = QGroupBox("Look around (virtual lens: what an eye at α sees)")
        lb = QVBoxLayout(lens_box)
        self.lens_view = ImageView(placeholder="the display's view appears here")
        lb.addWidget(self.lens_view, 1)
        srow = QHBoxLayout()
        srow.addWidget(QLabel("α:"))
        self.lens_slider = QSlider(Qt.Orientation.Horizontal)
        self.lens_slider.setObjectName("look_around")
        self.lens_slider.setRange(-200, 200)
        srow.addWidget(self.lens_slider, 1)
        self.lens_label = QLabel("0.0°")
        self.lens_label.setMinimumWidth(50)
        srow.addWidget(self.lens_label)
        lb.addLayout(srow)
        return lens_box

    def _connect(self) -> None:
        self.save_button.clicked.connect(self.save_as)
        self.reassemble_button.clicked.connect(self.reassemble)
        self.lens_slider.valueChanged.connect(self._lens_moved)
        self.lens_slider.sliderReleased.connect(self._lens_request)
        self.items.activated.connect(self.model.select_quilt)
        self.model.on("quilts", self._items_changed)
        self.model.on("quilt", self._quilt_changed)
        self.model.on("calibration", lambda _c: self._quilt_changed(self.model.quilt))

    def calibration(self):
        """The display's calibration (connected or discovered), else the Portrait's."""
        cal = self.model.calibration
        if cal is None:
            cal = Calibration.portrait_mock()
        return cal

    # -- the quilts ---------------------------------------------------------------------
    def _items_changed(self, items) -> None:
        self.items.blockSignals(True)
        self.items.clear()
        for item in items:
            self.items.addItem(item.label)
            self.items.setItemData(
                self.items.count() - 1, item.details, Qt.ItemDataRole.ToolTipRole
            )
        if self.model.current is not None:
            self.items.setCurrentIndex(self.model.current)
        self.items.blockSignals(False)
        self.items.setEnabled(bool(items))

    def _quilt_changed(self, quilt) -> None:
        item = self.model.current_quilt()
        has = item is not None
        for w in (self.save_button, self.reassemble_button, self.lens_slider):
            w.setEnabled(has)
        self._native = None
        self._native_key = None
        self._stop_lens_all()
        self.lens_view.set_image(None)  # never the look-around of the quilt before
        self.lens_image = None
        self.lens_view.set_placeholder(
            "the display's view appears here" if not has else "computing the view at α…"
        )
        if not has:
            self.view.set_image(None)
            self.info.setText("no quilt yet: run a sweep")
            return
        self.items.setCurrentIndex(self.model.current)
        lay = item.layout
        self.view.set_image(item.quilt, fit=True)
        self.info.setText(
            f"{item.name}: {item.kind}, {lay.cols} × {lay.rows} views, "
            f"{lay.width} × {lay.height} px, tile {lay.tile_width} × {lay.tile_height}"
        )
        for spin, v in ((self.width_spin, lay.width), (self.height_spin, lay.height)):
            spin.blockSignals(True)
            spin.setValue(v)
            spin.blockSignals(False)
        self.fit_combo.setCurrentIndex(max(0, self.fit_combo.findData(item.fit)))
        half = int(round(self.calibration().view_cone_deg / 2 * 10))
        self.lens_slider.blockSignals(True)
        self.lens_slider.setRange(-half, half)
        self.lens_slider.blockSignals(False)
        self._lens_request()  # the look-around of this quilt, at once

    def showEvent(self, event):  # noqa: N802
        super().showEvent(event)
        if self.model.quilt is not None and not self.lens_view.has_image:
            self._lens_request()
        self._start_lens_all()

    def reassemble(self) -> None:
        """The selected item at the size and fit of the fields (in a worker)."""

        item = self.model.current_quilt()
        if item is None:
            return
        try:
            new = QuiltLayout(
                item.layout.cols,
                item.layout.rows,
                self.width_spin.value(),
                self.height_spin.value(),
                quilt_aspect=item.layout.quilt_aspect,  # a display model's panel aspect
            )
        except Hol2LFDError as err:
            self.report_error("re-assemble", err)
            return
        fit = self.fit_combo.currentData()
        self.begin("re-assemble", f"{item.name} at {new.width} × {new.height} ({fit})…")
        w = make_job(reassemble_item, item, new, fit, name="re-assemble")
        w.returned.connect(lambda q, it=item, lay=new, f=fit: self._reassembled(it, q, lay, f))
        self.start_worker(w, error=lambda err: self.report_error("re-assemble", err))

    def _reassembled(self, item, quilt, layout, fit) -> None:
        item.fit = fit
        self.model.replace_quilt(item, quilt, layout)
        self.finish("re-assemble", f"{item.name}: {layout.width} × {layout.height} ({fit})")
        self.reassembled.emit(quilt)

    # -- look around --------------------------------------------------------------------
    def alpha_deg(self) -> float:
        return self.lens_slider.value() / 10.0

    def _lens_moved(self, _v) -> None:
        self.lens_label.setText(f"{self.alpha_deg():.1f}°")
        if not self.lens_slider.isSliderDown():
            self._lens_request()

    def _lens_key(self):
        quilt, layout = self.model.quilt, self.model.layout
        return (id(quilt), layout, self.calibration())

    def _lens_k(self, alpha: float) -> int:
        layout, cal = self.model.layout, self.calibration()
        return view_for_angle(alpha, view_cone_deg=cal.view_cone_deg, n_views=layout.n_views)

    def _lens_request(self) -> None:
        """Show what an eye at α sees: the view's picture when the quilt's pictures are
        made (at once), else computed now; the first request of a quilt also starts
        making every view's picture (once per quilt, issue 26, 3)."""
        if self.model.quilt is None:
            return
        alpha = self.alpha_deg()
        self._lens_t0 = time.perf_counter()
        if self._native_key == self._lens_key():
            img = self.lens_cache.get(self._lens_k(alpha))
            if img is not None:
                self._lens_ready(img, alpha, self._native_key)
                return
        self._lens_pending = alpha
        if self._lens_worker is None:
            self._lens_next()

    def _lens_next(self) -> None:
        if self._lens_pending is None or self.model.quilt is None:
            return
        alpha, self._lens_pending = self._lens_pending, None
        cal = self.calibration()
        quilt, layout = self.model.quilt, self.model.layout
        key = self._lens_key()
        if self._native is None or self._native_key != key:
            w = make_job(display_jobs.native, quilt, layout, cal, name="native")
            w.returned.connect(lambda nat, k=key: self._native_ready(nat, k))
            self._lens_pending = alpha
        else:
            img = self.lens_cache.get(self._lens_k(alpha))
            if img is not None:
                self._lens_ready(img, alpha, key)
                return
            w = make_job(display_jobs.lens_view, self._native, cal, layout.n_views, alpha,
                         name="lens")  # fmt: skip
            w.returned.connect(lambda img, a=alpha, k=key: self._lens_ready(img, a, k))
        self._lens_worker = self.start_worker(
            w, error=lambda err: self.report_error("look around", err), done=self._lens_done
        )

    def _native_ready(self, native, key) -> None:
        if key != self._lens_key():
            return  # made for a quilt no longer selected
        self._native, self._native_key = native, key
        self._stop_lens_all()
        if self.isVisible():  # looked at: every view's picture, for steps at once
            self._start_lens_all()

    def _start_lens_all(self) -> None:
        key = self._native_key
        if self._lens_all is not None or key is None or key != self._lens_key():
            return
        first = self._lens_k(self._lens_pending if self._lens_pending is not None
                             else self.alpha_deg())  # fmt: skip
        w = make_job(display_jobs.lens_views, self._native, key[2], self.model.layout.n_views,
                     first, name="look-around views")  # fmt: skip
        self._lens_all = self.start_worker(
            w,
            progress=lambda ev, k=key: self._lens_made(ev, k),
            error=lambda err: self.report_error("look around", err),
            cancelled=lambda: None,
        )

    def _lens_made(self, ev, key) -> None:
        if key != self._native_key or ev.payload is None:
            return
        k, img = ev.payload
        self.lens_cache[k] = img

    def _stop_lens_all(self) -> None:
        if self._lens_all is not None:
            self._lens_all.quit()
            self._lens_all = None
        self.lens_cache = {}

    def _lens_ready(self, image, alpha, key=None) -> None:
        if key is not None and key != self._lens_key():
            return  # the picture of the quilt that was selected before
        self.lens_view.set_image(image)
        self.lens_image = image  # what the look-around shows now
        self.lens_renders += 1
        self.lens_step_s = time.perf_counter() - getattr(self, "_lens_t0", time.perf_counter())
        self.lens_shown.emit(alpha)

    def _lens_done(self) -> None:
        self._lens_worker = None
        self._lens_next()

    # -- saving -------------------------------------------------------------------------
    def default_filename(self) -> str:
        """The selected item's file name: ``<item name>_qs<cols>x<rows>a<aspect>.<fmt>``."""

        item = self.model.current_quilt()
        if item is None:
            return ""
        return quilt_filename(item.name, item.layout, item.fmt)

    def save_as(self) -> None:
        if self.model.current_quilt() is None:
            self.stopped("save quilt", "no quilt to save yet: run a sweep (Ctrl+R) or make "
                         "SHT views first")  # fmt: skip
            return
        folder = self.start_dir("quilt")
        path, _ = QFileDialog.getSaveFileName(
            self,
            "Save quilt",
            str(Path(folder) / self.default_filename()),
            "PNG (*.png);;JPEG (*.jpg)",
        )
        if path:
            self.save_to(path)

    def save_to(self, path) -> None:
        """Save the selected quilt (and its JSON sidecar) to ``path`` in a worker."""

        item = self.model.current_quilt()
        if item is None:
            return
        path = Path(path)
        # the pipeline's metadata as it is (a sweep's file then equals the CLI's, byte for
        # byte); an item without a name in it gets its own
        meta = {"name": item.name, **item.meta}
        quilt, layout = item.quilt, item.layout

        def job(cancel=None):
            return save_quilt(path, quilt, layout, meta)

        self.begin("save quilt", f"saving {path.name}…")
        self.save_button.setEnabled(False)
        w = make_job(job, name="save quilt")
        w.returned.connect(lambda out, it=item, q=quilt: self._saved(out, it, q))
        self.start_worker(
            w,
            error=lambda err: self.report_error("save quilt", err),
            done=lambda: self.save_button.setEnabled(self.model.quilt is not None),
        )

    def _saved(self, out, item, quilt) -> None:
        self.settings.set("dirs/quilt", str(Path(out).parent))
        if item.quilt is quilt:  # not re-assembled meanwhile: sends use the file's bytes
            item.path = Path(out)
        self.finish("save quilt", f"saved {out}")
        self.saved.emit(str(out))
