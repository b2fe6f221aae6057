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

from hol2lfd_qt.app.sht import default_view_pixels
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.models import QuiltItem, plain_name, quilt_layout
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.pages.sht_form import ShtForm
from hol2lfd_qt.gui.sht_jobs import (
    example_object,
    field_and_maps,
    load_object,
    rotate_and_maps,
    save_field,
    views_and_quilt,
)
from hol2lfd_qt.gui.widgets import (
    set_status,
)
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.progress import CancelToken

# -- the page -----------------------------------------------------------------------------


class ShtPage(ShtForm, Page):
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

    # -- object and plan ----------------------------------------------------------------
    def _changed(self, *_) -> None:
        self._timer.start()

    def _grid_changed(self, *_) -> None:
        self.n_label.setText(f"= {self.cols.value() * self.rows.value()} views")

    def object_key(self):
        kind = self.source.currentData()
        if kind == "csv":
            return ("csv", self.csv_field.text())
        lam = self.wavelength.value() * 1e-9 if kind == "ball" else None
        return (kind, self.size.value() * 1e-6, lam)

    def refresh(self) -> None:
        """Make the object when its fields changed (in a worker), then the plan."""
        self._timer.stop()
        self._update_enabled()
        key = self.object_key()
        if key == self._obj_key and self.obj is not None:
            return self.update_plan()
        if self._obj_worker is not None:
            self._obj_again = True
            return None
        if key[0] == "csv" and not key[1]:
            self.obj, self._obj_key = None, key
            self.object_info.setText("choose a CSV file: x,y,z,amplitude per line, metres")
            return self._plan_result(None, "no point cloud file chosen", "", "plain")
        if key[0] == "csv":
            w = make_job(load_object, key[1], name="load points")
        else:
            w = make_job(
                example_object,
                key[0],
                size_m=key[1],
                wavelength_m=self.wavelength.value() * 1e-9,
                name="example object",
            )
        w.returned.connect(lambda obj, k=key: self._object_ready(obj, k))
        w.errored.connect(lambda err, k=key: self._object_failed(err, k))
        w.finished.connect(self._object_done)
        self._obj_worker = w
        set_status(self.plan_status, "making the object…", "plain")
        self.pool.start(w)
        return None

    def _object_ready(self, obj, key) -> None:
        self.obj, self._obj_key = obj, key
        from hol2lfd_qt.app.sht import radius

        kind = "voxels" if hasattr(obj, "pitch_m") else "points"
        self.object_info.setText(
            f"{obj.name or 'object'}: {obj.n:,} {kind}, radius a = {radius(obj) * 1e6:.4g} µm"
        )
        if key[0] == "csv":
            self.log(f"SHT: loaded {obj.n} points from {key[1]}")

    def _object_failed(self, err, key) -> None:
        self.obj, self._obj_key = None, key
        self.object_info.setText("")
        self.report_error("SHT object", err)
        self._plan_result(None, f"object: {err}", "", "error", log=False)

    def _object_done(self) -> None:
        self._obj_worker = None
        if self._obj_again or self.object_key() != self._obj_key:
            self._obj_again = False
            self.refresh()
        elif self.obj is not None:
            self.update_plan()

    def sphere_kwargs(self) -> dict:
        return dict(
            wavelength_m=self.wavelength.value() * 1e-9,
            radius_m=self.radius.value() * 1e-6,
            lmax=self.lmax.value() or None,
            kernel=self.kernel.currentData(),
            backend=self.backend.currentData(),
        )

    def update_plan(self):
        """``plan()`` of the fields on the current object; shows it, its warning or why it
        is refused. Returns the Plan or ``None``."""
        from hol2lfd_qt.app.sht import SHTAccuracyWarning, plan

        if self.obj is None:
            return None
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", SHTAccuracyWarning)
                pl = plan(self.obj, **self.sphere_kwargs())
        except Hol2LFDError as err:
            return self._plan_result(None, str(err), "", "error")
        warn = "; ".join(
            str(w.message) for w in caught if issubclass(w.category, SHTAccuracyWarning)
        )
        return self._plan_result(pl, "", warn, "info")

    def _plan_result(self, pl, error: str, warn: str, kind: str, *, log: bool = True):
        self.current_plan = pl
        self.plan_error = error
        self.plan_warning = warn
        if pl is not None:
            err = (
                f"; predicted error {pl.predicted_error:.1e}"
                if pl.kernel == "exact"
                else "; Sando's kernel: not the radiated field (≈ −P_l(0)/R per degree)"
            )
            self.plan_label.setText(f"Plan: {pl.describe()}{self._measured(pl)}{err}")
            set_status(self.plan_status, "ready to run", "info")
        else:
            self.plan_label.setText("Plan: —")
            set_status(self.plan_status, f"cannot run: {error}", kind)
        self.warning.setText(f"Accuracy: {warn}" if warn else "")
        self.warning.setVisible(bool(warn))
        msg = error or warn
        if log and msg and msg != self._logged_plan_msg and kind in ("error", "info"):
            self.log(f"SHT plan: {msg}", "error" if error else "warning")
        self._logged_plan_msg = msg
        self._update_enabled()
        self.planned.emit(pl is not None, error or (pl.describe() if pl else ""))
        return pl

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
        from hol2lfd_qt.app.sht import SHTAccuracyWarning, spherical_field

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

    def _measured(self, pl) -> str:
        """The plan's time as this machine turned out to need (issue 26, 5): the ratio
        of the last field's wall time to its plan's estimate, kept in the settings."""
        factor = self.settings.get("sht/time_factor")
        last = self.settings.get("sht/last_run") or {}
        if not isinstance(factor, int | float) or factor <= 0:
            return ""
        return (f" (on this machine about {pl.estimate.seconds * factor:,.1f} s, by the last "
                f"run: lmax {last.get('lmax', '?')} in {last.get('seconds', 0):.2f} s)")  # fmt: skip

    def _remember_speed(self, estimated_s: float | None, took_s: float, lmax: int) -> None:
        if not estimated_s or estimated_s <= 0 or took_s <= 0:
            return
        factor = took_s / estimated_s
        self.settings.set("sht/time_factor", factor)
        self.settings.set("sht/last_run", {"lmax": lmax, "seconds": took_s})
        self.log(f"SHT plan estimated {estimated_s:.2f} s, the field took {took_s:.2f} s "
                 f"(×{factor:.2g}; later plans say so)")  # fmt: skip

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
        from hol2lfd_qt.app.sht import radius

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
