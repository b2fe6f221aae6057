"""SHT page: spherical holograms by spherical-harmonic transform (:mod:`hol2lfd_qt.sht`).

An object (a CSV point cloud or a built-in example) and the sphere (wavelength, radius R,
lmax, kernel, backend) give a *plan*, shown live as the fields change: k·a, lmax, memory,
time and the predicted error; a refused plan (R inside the object, too much memory) is
shown as an error and disables Run, an accuracy warning (R close to the object, lmax below
the band limit) as a banner. **Run** computes the field on the sphere in a worker thread
(progress, Cancel) and shows its amplitude and phase as equirectangular maps; **Save
field…** writes the npz and the two map PNGs; **Rotate** turns the hologram (α, β, γ in
degrees, z-y-z); **Make views** decodes a horizontal sweep of views (each view shown as it
arrives), assembles them into a quilt and hands it to the Quilt page (virtual lens, Save
As, Send) the way the Run page does.

The numerics are all in :mod:`hol2lfd_qt.sht` and :mod:`hol2lfd_qt.quilt`; this module only
builds the objects, arranges the calls and turns arrays into pictures.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np
from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import (
    QApplication,
    QFileDialog,
    QHBoxLayout,
)

from hol2lfd_qt.app.sht import SHTAccuracyWarning, default_view_pixels, radius, spherical_field
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.models import QuiltItem, quilt_layout
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.pages.sht_form import ShtForm
from hol2lfd_qt.gui.pages.sht_plan import ShtPlanning
from hol2lfd_qt.gui.recipe_state import plain_name
from hol2lfd_qt.gui.sht_jobs import (
    field_and_maps,
    rotate_and_maps,
    save_field,
    views_and_quilt,
)
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.progress import CancelToken

# -- the page -----------------------------------------------------------------------------


class ShtPage(ShtPlanning, ShtForm, Page):
    key = "sht"
    title = "SHT"
    #: (ok, message) after every plan
    planned = Signal(bool, str)
    field_ready = Signal(object)  # the SphericalField on show
    view_done = Signal(int, object)  # index, raw image
    quilt_ready = Signal(object)
    finished = Signal(str, str)  # job ("field" | "rotate" | "views"), outcome

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        outer = QHBoxLayout(self)
        outer.setContentsMargins(6, 6, 6, 6)
        left = self._controls_column(outer)
        left.addWidget(self._object_box())
        left.addWidget(self._sphere_box())
        self._plan_rows(left)
        left.addLayout(self._field_buttons())
        left.addWidget(self._rotate_box())
        left.addWidget(self._views_box())
        self._progress_rows(left)
        left.addStretch(1)
        self._fit_controls()
        outer.addWidget(self._pictures(), 3)
        self._init_state()
        self._connect()
        self._restore()
        self._grid_changed()
        self._changed()

    def _init_state(self) -> None:
        self.obj = None
        self._obj_key = None
        self._obj_worker: Job | None = None
        self._obj_again = False
        self.current_plan = None
        self.plan_warning = ""
        self.plan_error = ""
        self._logged_plan_msg = ""
        self.sph = None
        self.sph_obj = None
        self.amplitude = None
        self.phase = None
        self.views = None
        self.worker: Job | None = None
        self.job = ""
        self.views_received = 0
        self._cancel_requested = False
        self._t0 = 0.0
        self._n_views = 0

    def _connect(self) -> None:
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(120)
        self._timer.timeout.connect(self.refresh)
        for w in (self.size, self.wavelength, self.radius, self.lmax):
            w.valueChanged.connect(self._changed)
        for w in (self.source, self.kernel, self.backend):
            w.currentIndexChanged.connect(self._changed)
        self.csv_field.changed.connect(self._changed)
        for w in (self.cols, self.rows):
            w.valueChanged.connect(self._grid_changed)
        self.run_button.clicked.connect(self.run)
        self.cancel_button.clicked.connect(self.cancel)
        self.save_button.clicked.connect(self.save_as)
        self.rotate_button.clicked.connect(self.rotate)
        self.views_button.clicked.connect(self.make_views)

    @property
    def running(self) -> bool:
        return self.worker is not None

    def _update_enabled(self) -> None:
        running = self.worker is not None
        ok = self.current_plan is not None
        self.run_button.setEnabled(ok and not running)
        self.run_button.setToolTip(
            "Compute the field on the sphere" if ok else (self.plan_error or "no object yet")
        )
        has = self.sph is not None and not running
        for w in (self.save_button, self.rotate_button, self.views_button):
            w.setEnabled(has)
        self.cancel_button.setEnabled(running)
        self.source.setEnabled(not running)
        self.csv_field.setEnabled(self.source.currentData() == "csv")
        self.size.setEnabled(self.source.currentData() != "csv")

    # -- fields ---------------------------------------------------------------------------
    def _changed(self, *_) -> None:
        self._timer.start()
        self._mark_out_of_date()

    def _mark_out_of_date(self) -> None:
        """The maps and views on show were made with other object or sphere fields."""
        if self.sph is None or self.worker is not None:
            return
        note = " — out of date: the object or sphere changed since (Run field)"
        text = self.field_info.text()
        if note not in text:
            self.field_info.setText(text + note)

    def _grid_changed(self, *_) -> None:
        self.n_label.setText(f"= {self.cols.value() * self.rows.value()} views")

    # -- running ------------------------------------------------------------------------
    def _start(self, job: str, worker: Job, message: str) -> None:
        self.job = job
        self._focus_before = QApplication.focusWidget()  # the button pressed, usually
        self._cancel_requested = False
        self.progress_bar.setValue(0)
        self._t0 = time.perf_counter()
        self.worker = worker
        self.begin(f"SHT {job}", message)
        self.start_worker(worker, progress=self._progress, error=self._error,
                          cancelled=self._cancelled, done=self._done)  # fmt: skip
        self._update_enabled()

    def run(self) -> None:
        """Compute the field on the sphere (in a worker) and show its maps."""
        if self.worker is not None or not self.run_button.isEnabled():
            return

        pl = self.update_plan()
        if pl is None:
            return
        obj = self.obj
        token = CancelToken()
        try:  # the plan is checked (and its warning caught) here, in the GUI thread
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", SHTAccuracyWarning)  # shown as the banner
                gen = spherical_field(obj, **self.sphere_kwargs(), cancel=token)
        except Hol2LFDError as err:
            self.report_error("SHT field", err)
            return
        w = make_job(field_and_maps, gen, cancel=token, name="sht field")
        self._run_estimate_s = pl.estimate.seconds
        w.returned.connect(lambda out, o=obj: self._field_result(out, o))
        self._start("field", w, f"computing the field: {pl.describe()}")

    def _field_result(self, out, obj) -> None:
        sph, amp, phase = out
        dt = time.perf_counter() - self._t0
        self._remember_speed(self._run_estimate_s, dt, sph.lmax)
        self.sph_obj = obj
        self._show_field(sph, amp, phase)
        t = sph.timings
        msg = (
            f"field done in {dt:.2f} s (spectrum {t.get('spectrum', 0):.3f} s, SHT "
            f"{t.get('sht', 0):.3f} s)"
        )
        self.finish("SHT field", msg)

    def _show_field(self, sph, amp, phase, note: str = "") -> None:
        self.sph, self.amplitude, self.phase = sph, amp, phase
        self.views = None
        self.amp_view.set_image(amp, fit=True)
        self.phase_view.set_image(phase, fit=True)
        self.field_info.setText(
            f"Field on R = {sph.radius_m * 1e6:.4g} µm, λ = {sph.wavelength_m * 1e9:.4g} nm, "
            f"lmax {sph.lmax}, {sph.kernel} kernel; GLQ grid {sph.field.shape[0]} × "
            f"{sph.field.shape[1]}, maps {amp.shape[1]} × {amp.shape[0]}" + note
        )
        self.field_ready.emit(sph)

    def rotate(self) -> None:
        """Rotate the field on show by (α, β, γ) (in a worker); the maps follow."""
        if self.worker is not None or self.sph is None:
            return
        a, b, g = self.alpha.value(), self.beta.value(), self.gamma.value()
        w = make_job(
            rotate_and_maps,
            self.sph,
            alpha_deg=a,
            beta_deg=b,
            gamma_deg=g,
            backend=self.backend.currentData(),
            name="sht rotate",
        )
        note = f"; rotated by α = {a:g}°, β = {b:g}°, γ = {g:g}°"
        w.returned.connect(lambda out, n=note: self._rotated(out, n))
        self._start("rotate", w, f"rotating the field (α = {a:g}°, β = {b:g}°, γ = {g:g}°)…")

    def _rotated(self, out, note) -> None:
        self._show_field(*out, note=note)
        self.finish("SHT rotate", "field" + note.split(";", 1)[1])

    def view_settings(self) -> dict:
        """The decoding parameters of the fields (fov and pixels resolved when 'auto')."""

        sph = self.sph
        a = radius(self.sph_obj)  # the object the field was computed for
        fov = self.fov.value() * 1e-6 or 2.2 * a
        psi = self.aperture.value()
        n = self.pixels.value() or default_view_pixels(
            aperture_deg=psi, fov_m=fov, wavelength_m=sph.wavelength_m
        )
        n_views = self.cols.value() * self.rows.value()
        angles = np.linspace(self.theta_min.value(), self.theta_max.value(), n_views)
        return dict(
            h_angles_deg=angles,
            aperture_deg=psi,
            fov_m=fov,
            n_pixels=n,
            focus_m=self.focus.value() * 1e-6,
            backend=self.backend.currentData(),
        )

    def make_views(self) -> None:
        """Decode the horizontal sweep, assemble the quilt, hand it to the Quilt page."""
        if self.worker is not None or self.sph is None:
            return
        kw = self.view_settings()
        layout = quilt_layout(self.cols.value(), self.rows.value(), self.model.device)
        self.views_received = 0
        self._n_views = len(kw["h_angles_deg"])
        self._angles = kw["h_angles_deg"]
        w = make_job(
            views_and_quilt,
            self.sph,
            layout=layout,
            fit=self.model.fit,
            cancel=CancelToken(),
            name="sht views",
            **kw,
        )
        w.returned.connect(lambda out, lay=layout, k=kw: self._views_result(out, lay, k))
        self._start(
            "views",
            w,
            f"decoding {self._n_views} views ({kw['n_pixels']} px, fov "
            f"{kw['fov_m'] * 1e6:.3g} µm, ψ = {kw['aperture_deg']:g}°)…",
        )

    def _progress(self, ev) -> None:
        if ev.total:
            self.progress_bar.setValue(int(1000 * ev.done / ev.total))
        if self.job == "views" and ev.stage == "view" and ev.payload is not None:
            i = ev.done - 1
            self.views_received += 1
            raw = ev.payload
            peak = float(raw.max())
            self.live_view.set_image(raw / peak if peak > 0 else raw)
            ang = float(self._angles[i]) if 0 <= i < len(self._angles) else float("nan")
            self.view_label.setText(
                f"view {i} of {ev.total}: θ = {ang:+.2f}° (scaled to its own peak)"
            )
            self.view_done.emit(i, raw)
        elif ev.message:
            frac = ev.done / ev.total if ev.total else None
            self.progress(f"SHT {self.job}", frac, f"{ev.stage}: {ev.message}")

    def _views_result(self, out, layout, kw) -> None:
        views, quilt = out
        dt = time.perf_counter() - self._t0
        self.views = views
        name = plain_name(f"sht_{self.sph_obj.name or 'object'}")
        item = self.model.add_quilt(
            QuiltItem(
                name=name,
                kind="sht",
                quilt=quilt,
                layout=layout,
                fit=self.model.fit,
                views=list(views),
                meta=self._quilt_meta(kw),
            )
        )
        self.finish(
            "SHT views",
            f"{len(views)} views in {dt:.2f} s; quilt {item.name} {layout.width} × "
            f"{layout.height} ({layout.cols} × {layout.rows}): see the Quilt page",
        )
        self.quilt_ready.emit(quilt)

    def _quilt_meta(self, kw) -> dict:
        sph = self.sph
        return {
            "sht": {
                "object": self.sph_obj.name,
                "wavelength_m": sph.wavelength_m,
                "radius_m": sph.radius_m,
                "lmax": sph.lmax,
                "kernel": sph.kernel,
                "h_angles_deg": [float(a) for a in kw["h_angles_deg"]],
                "aperture_deg": kw["aperture_deg"],
                "fov_m": kw["fov_m"],
                "n_pixels": kw["n_pixels"],
                "focus_m": kw["focus_m"],
            }
        }

    def cancel(self) -> None:
        if self.worker is None:
            return
        self._cancel_requested = True
        self.worker.cancel()
        self.progress(f"SHT {self.job}", None, "cancelling…")
        self.log(f"SHT {self.job}: cancel requested")

    def _error(self, err) -> None:
        self.report_error(f"SHT {self.job}", err)

    def _cancelled(self) -> None:
        extra = (
            f" after {self.views_received} view(s); no quilt was made"
            if self.job == "views"
            else "; the field on show is unchanged"
        )
        self.stopped(f"SHT {self.job}", f"{self.job} cancelled{extra}")

    def _done(self) -> None:
        outcome = self.worker.outcome if self.worker is not None else "error"
        job = self.job
        self.worker = None
        self._update_enabled()
        back = getattr(self, "_focus_before", None)
        if back is not None and back.isEnabled() and back.isVisible():
            back.setFocus()  # the keyboard stays where it was (not in the Rotate α box)
        self.finished.emit(job, outcome or "error")

    # -- saving -------------------------------------------------------------------------
    def save_as(self) -> None:
        if self.sph is None:
            return
        folder = self.start_dir("sht")
        path, _ = QFileDialog.getSaveFileName(
            self, "Save spherical field", str(Path(folder) / "sht_field.npz"), "NumPy npz (*.npz)"
        )
        if path:
            self.save_to(path)

    def save_to(self, path) -> None:
        """Write the field (npz) and its maps beside it, in a worker."""
        if self.sph is None:
            return
        self.settings.set("dirs/sht", str(Path(path).parent))
        w = make_job(save_field, self.sph, path, name="sht save")
        w.returned.connect(self._saved)
        w.errored.connect(lambda err: self.report_error("SHT save", err))
        w.finished.connect(self._update_enabled)
        self.save_button.setEnabled(False)
        self.begin("SHT save", f"saving {Path(path).name}…")
        self.pool.start(w)

    def _saved(self, paths) -> None:
        names = ", ".join(str(p) for p in paths)
        self.finish("SHT save", f"field saved: {names}")

    # -- settings -----------------------------------------------------------------------
    _SPINS = (
        "size",
        "wavelength",
        "radius",
        "lmax",
        "alpha",
        "beta",
        "gamma",
        "theta_min",
        "theta_max",
        "cols",
        "rows",
        "aperture",
        "focus",
        "fov",
        "pixels",
    )
    _COMBOS = ("source", "kernel", "backend")

    def _restore(self) -> None:
        d = self.settings.get("sht/last")
        if not isinstance(d, dict):
            return
        for name in self._SPINS:
            if isinstance(d.get(name), int | float):
                getattr(self, name).setValue(d[name])
        for name in self._COMBOS:
            i = getattr(self, name).findData(d.get(name))
            if i >= 0:
                getattr(self, name).setCurrentIndex(i)
        if d.get("csv"):
            self.csv_field.edit.setText(str(d["csv"]))

    def save_settings(self) -> None:
        d = {name: getattr(self, name).value() for name in self._SPINS}
        d.update({name: getattr(self, name).currentData() for name in self._COMBOS})
        d["csv"] = self.csv_field.text()
        self.settings.set("sht/last", d)
