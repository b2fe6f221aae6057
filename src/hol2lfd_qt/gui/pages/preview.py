"""Preview page: one view at the angle under a slider, rendered by the fast path in a worker;
autofocus as a cancellable worker whose result (the chosen distance, sharpness against
distance, Apply) is shown here.

The view is re-rendered when the slider is released (and coarsely while it is dragged); a
request made while a render runs replaces any older pending one, so the page always ends on
the angle the slider shows. Zoom with the wheel, pan by dragging, double-click to fit.
"""

from __future__ import annotations

import time

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QSlider,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from hol2lfd_qt.app.live_render import tile_for_angle
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.jobs import PreviewSession, autofocus_range, run_autofocus
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.widgets import FocusPlot, ImageView, card_label
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.progress import CancelToken

STEPS_PER_DEG = 10


class PreviewPage(Page):
    key = "preview"
    title = "Preview"
    rendered = Signal(object)  # the displayed image (float [0,1] H×W×C)
    focused = Signal(float)  # distance_m found by autofocus
    focus_finished = Signal(str)  # "result" | "cancelled" | "error"
    distance_applied = Signal(float)  # Apply: this distance for the sweep (the window sets it)

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        lay = self.scroll_layout()
        lay.addLayout(self._slider_row())
        split = QSplitter(Qt.Orientation.Horizontal)
        self.view = ImageView(placeholder="load a hologram, then move the slider")
        split.addWidget(self.view)
        split.addWidget(self._focus_box())
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 1)
        lay.addWidget(split, 1)
        self.session = PreviewSession()
        self._worker: Job | None = None
        self._pending: tuple | None = None
        self._shown_key: tuple | None = None  # view_key() of the final picture shown
        self._focus_worker: Job | None = None
        self.last_latency_s: float | None = None
        self.last_focus = None
        self.renders = 0
        self._connect()
        self._update_enabled()

    # -- building -------------------------------------------------------------------------
    def _slider_row(self) -> QHBoxLayout:
        top = QHBoxLayout()
        top.addWidget(QLabel("θ:"))
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setObjectName("angle")
        self.slider.setRange(-200, 200)
        self.slider.setValue(0)
        self.slider.setTracking(True)
        top.addWidget(self.slider, 1)
        self.angle_label = QLabel("0.0°")
        self.angle_label.setMinimumWidth(60)
        top.addWidget(self.angle_label)
        self.live = QCheckBox("coarse while dragging")
        self.live.setChecked(True)
        top.addWidget(self.live)
        self.fit_button = QPushButton("Fit")
        top.addWidget(self.fit_button)
        return top

    def _focus_box(self) -> QWidget:
        box = QGroupBox("Autofocus")
        box.setMinimumWidth(220)
        col = QVBoxLayout(box)
        row = QHBoxLayout()
        self.focus_button = QPushButton("Autofocus")
        self.focus_button.setObjectName("autofocus")
        self.focus_button.setToolTip(
            "Find the distance that maximises sharpness (coarse to fine); zoom in first to "
            "focus on a part of the picture"
        )
        self.focus_cancel = QPushButton("Cancel")
        self.focus_cancel.setObjectName("autofocus_cancel")
        self.focus_cancel.setToolTip("Stop the autofocus (Esc)")
        row.addWidget(self.focus_button)
        row.addWidget(self.focus_cancel)
        col.addLayout(row)
        self.focus_progress = QProgressBar()
        self.focus_progress.setRange(0, 1000)
        self.focus_progress.setValue(0)
        col.addWidget(self.focus_progress)
        self.focus_label = card_label("no autofocus yet")
        self.focus_label.setObjectName("focus_result")
        col.addWidget(self.focus_label)
        self.focus_plot = FocusPlot()
        self.focus_plot.setObjectName("focus_plot")
        col.addWidget(self.focus_plot, 1)
        self.apply_button = QPushButton("Apply this distance")
        self.apply_button.setObjectName("apply_focus")
        self.apply_button.setToolTip("Put the chosen distance into the Parameters page")
        col.addWidget(self.apply_button)
        return box

    def _connect(self) -> None:
        self.slider.valueChanged.connect(self._slider_moved)
        self.slider.sliderReleased.connect(self._slider_released)
        self.fit_button.clicked.connect(self.view.fit)
        self.focus_button.clicked.connect(self.autofocus)
        self.focus_cancel.clicked.connect(self.cancel)
        self.apply_button.clicked.connect(self.apply_focus)
        self.model.on("hologram", lambda _h: self._inputs_changed())
        events = self.model.state.events  # the recipe's own typed events, on change only
        events.sweep.connect(lambda *_a: self._params_changed())
        events.colour.connect(lambda *_a: self._params_changed())

    # -- state --------------------------------------------------------------------------
    def _update_enabled(self) -> None:
        running = self._focus_worker is not None
        self.focus_button.setEnabled(self.model.hologram is not None and not running)
        self.focus_cancel.setEnabled(running)
        self.apply_button.setEnabled(self.last_focus is not None and not running)

    @property
    def running(self) -> bool:
        return self._focus_worker is not None

    def _inputs_changed(self) -> None:
        self.session.reset()
        self.last_focus = None
        self.focus_plot.set_curve([], [], None)
        self.focus_label.setText("no autofocus yet")
        self._update_enabled()
        if self.isVisible():
            self.request(coarse=False)

    def _params_changed(self) -> None:
        p = self.model.params
        if p is None:
            return
        lo, hi = sorted(p.h_range_deg)
        lo_i, hi_i = int(round(lo * STEPS_PER_DEG)), int(round(hi * STEPS_PER_DEG))
        if hi_i == lo_i:
            lo_i, hi_i = lo_i - 1, hi_i + 1
        self.slider.blockSignals(True)
        self.slider.setRange(lo_i, hi_i)
        self.slider.blockSignals(False)
        self._show_angle()
        if self.isVisible() and self.model.hologram is not None:
            self.request(coarse=False)  # distance, aperture, view or colour changed

    def angle_deg(self) -> tuple[float, float]:
        """(θ, φ) under the slider: φ follows the sweep's linear φ range."""
        theta = self.slider.value() / STEPS_PER_DEG
        p = self.model.params
        if p is None:
            return theta, 0.0
        (t0, t1), (p0, p1) = p.h_range_deg, p.v_range_deg
        frac = 0.0 if t1 == t0 else (theta - t0) / (t1 - t0)
        return theta, p0 + frac * (p1 - p0)

    def show_angle(self, theta_deg: float, _phi_deg: float = 0.0) -> None:
        """Move the slider to ``theta_deg`` (φ follows the sweep) and render that view."""
        self.slider.setValue(int(round(theta_deg * STEPS_PER_DEG)))
        self.request(coarse=False)

    def tile(self) -> int | None:
        """The quilt tile (0 = the first view) whose view the slider shows: the tile the
        display (and the Display page's Live quilt) shows it in; None before a load."""
        try:
            recipe = self.model.recipe()
        except Hol2LFDError:
            return None

        return tile_for_angle(recipe, self.angle_deg()[0])

    def _show_angle(self) -> None:
        t, ph = self.angle_deg()
        k = self.tile()
        where = f" · quilt tile {k}" if k is not None else ""
        self.angle_label.setText(f"{t:.1f}°" + (f", φ {ph:.1f}°" if ph else "") + where)

    def _slider_moved(self, _v: int) -> None:
        self._show_angle()
        if self.slider.isSliderDown():
            if self.live.isChecked():
                self.request(coarse=True)
        else:  # keyboard, wheel, setValue: a final render
            self.request(coarse=False)

    def _slider_released(self) -> None:
        self.request(coarse=False)

    def view_key(self) -> tuple:
        """What the picture depends on: the hologram, the sweep fields, the colour and the
        view under the slider."""
        holo = self.model.hologram
        return (id(holo) if holo is not None else None, self.model.params,
                self.model.colour, self.angle_deg())  # fmt: skip

    @property
    def out_of_date(self) -> bool:
        """Whether the picture shown is not the view of the current parameters."""
        return self.view.has_image and self._shown_key != self.view_key()

    def showEvent(self, event):  # noqa: N802
        """Shown (Alt+3, Ctrl+P, a click on the tab): render when there is no picture or
        the one shown was made with other parameters (issue 26, 2)."""
        super().showEvent(event)
        if self.model.hologram is not None and (not self.view.has_image or self.out_of_date):
            self.request(coarse=False)

    # -- rendering ----------------------------------------------------------------------
    def request(self, *, coarse: bool = False) -> None:
        """Render the view under the slider (latest request wins)."""
        if self.model.hologram is None or self.model.params is None:
            return
        theta, phi = self.angle_deg()
        self._pending = (theta, phi, coarse, self.view_key())
        if self._worker is None:
            self._start_next()

    def _start_next(self) -> None:
        if self._pending is None:
            return
        theta, phi, coarse, key = self._pending
        self._pending = None
        holo, cfg = self.model.colour_inputs()
        t0 = time.perf_counter()
        w = make_job(
            self.session.render,
            holo,
            cfg,
            self.model.params,
            theta,
            phi,
            coarse=coarse,
            cancel=CancelToken(),
            name="preview",
        )
        w.returned.connect(
            lambda img, t0=t0, th=theta, c=coarse, k=key: self._shown(img, t0, th, c, k)
        )
        self._worker = self.start_worker(
            w, error=lambda err: self.report_error("preview", err), done=self._worker_done
        )

    def _worker_done(self) -> None:
        self._worker = None
        self._start_next()

    def _shown(self, image, t0: float, theta: float, coarse: bool, key=None) -> None:
        dt = time.perf_counter() - t0
        self.view.set_image(image)
        self._shown_key = None if coarse else key
        self.renders += 1
        if not coarse:
            self.last_latency_s = dt
        h, w = image.shape[:2]
        self.finish(
            "preview",
            f"θ = {theta:.1f}°: {w} × {h} px in {dt * 1e3:.0f} ms "
            f"({self.session.engine_name}{', coarse' if coarse else ''})",
            log=False,
        )
        self.rendered.emit(image)

    # -- autofocus ----------------------------------------------------------------------
    def autofocus(self) -> None:
        if self.model.hologram is None or self._focus_worker is not None:
            return
        holo, cfg = self.model.colour_inputs()
        lo, hi = autofocus_range(self.model.params.distance_m)
        roi = self.view.visible_fraction()  # zoomed in: focus on what is in view
        where = " in the region in view" if roi is not None else ""
        self.begin("autofocus", f"searching z in {lo * 1e3:.4g}…{hi * 1e3:.4g} mm{where}…")
        self.focus_progress.setValue(0)
        self._focus_curve: dict[float, float] = {}
        self._focus_scale = None
        self.focus_label.setText("searching…")  # not the last result beside a new curve
        w = make_job(
            run_autofocus, holo, cfg, self.model.params, roi, cancel=CancelToken(), name="autofocus"
        )
        self._focus_worker = self.start_worker(
            w,
            progress=self._focus_progress,
            result=self._focused,
            error=lambda err: self.report_error("autofocus", err),
            cancelled=self._focus_cancelled,
            done=self._focus_done,
        )
        self._update_enabled()

    def cancel(self) -> None:
        """Esc: stop the autofocus at its next step."""
        if self._focus_worker is not None:
            self._focus_worker.cancel()

    def _focus_progress(self, ev) -> None:
        frac = ev.done / ev.total if ev.total else None
        if frac is not None:
            self.focus_progress.setValue(int(1000 * frac))
        self.progress("autofocus", frac, ev.message or f"{ev.done} of {ev.total}")
        if isinstance(ev.payload, tuple) and len(ev.payload) == 3:
            z, value, scale = ev.payload  # the curve grows with the first (coarse) scan
            if self._focus_scale is None:
                self._focus_scale = scale
            if scale == self._focus_scale:
                self._focus_curve[z] = value
                self.focus_plot.set_curve(self._focus_curve, self._focus_curve.values(), None)

    def _focus_cancelled(self) -> None:
        """Cancelled: the panel shows the last complete search again (its curve, its
        distance, which Apply applies), or nothing (issue 26, 5)."""
        r = self.last_focus
        if r is not None:
            z = float(r.best_m)
            self.focus_plot.set_curve(r.distances_m, r.values, z)
            self.focus_progress.setValue(1000)
            self.focus_label.setText(f"last complete search: sharpest at z = {z * 1e3:.4f} mm "
                                     f"(the cancelled one is not kept)")  # fmt: skip
        else:
            self.focus_plot.set_curve([], [], None)
            self.focus_progress.setValue(0)
            self.focus_label.setText("no autofocus yet (cancelled)")
        self.stopped("autofocus", "cancelled; the distance is unchanged")

    def _focus_done(self) -> None:
        outcome = self._focus_worker.outcome if self._focus_worker is not None else "error"
        self._focus_worker = None
        self._update_enabled()
        self.focus_finished.emit(outcome or "error")

    def _focused(self, result) -> None:
        z = float(result.best_m)
        others = [m for m in result.local_maxima_m if abs(m - z) > result.depth_of_focus_m]
        extra = (
            "; other sharp planes near " + ", ".join(f"{m * 1e3:.4g}" for m in others[:3]) + " mm"
            if others
            else ""
        )
        self.last_focus = result
        self.focus_progress.setValue(1000)
        self.focus_label.setText(
            f"sharpest at z = {z * 1e3:.4f} mm ({result.metric}, "
            f"{len(result.distances_m)} distances){extra}"
        )
        self.focus_plot.set_curve(result.distances_m, result.values, z)
        self.apply_button.setEnabled(True)  # the search is over (its worker ends next)
        self.model.set_focus(result)
        self.finish("autofocus", f"sharpest at z = {z * 1e3:.4f} mm{extra}")
        self.focused.emit(z)

    def apply_focus(self) -> None:
        """Apply: the chosen distance goes into the sweep (the Parameters page)."""
        if self.last_focus is None:
            return
        z = float(self.last_focus.best_m)
        self.distance_applied.emit(z)
        self.finish("autofocus", f"distance set to {z * 1e3:.4f} mm")
