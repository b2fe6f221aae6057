"""The SHT page's object and its plan: the object made from the fields (in a worker), the
plan of the sphere's fields on it, its accuracy warning or why it is refused, and the time
the plan says as this machine turned out to need.

A mixin of :class:`~hol2lfd_qt.gui.pages.sht.ShtPage` (its widgets come from
:class:`~hol2lfd_qt.gui.pages.sht_form.ShtForm`, ``report_error``/``log`` from the page).
"""

from __future__ import annotations

import warnings

from hol2lfd_qt.app.sht import SHTAccuracyWarning, plan, radius
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.sht_jobs import example_object, load_object
from hol2lfd_qt.gui.widgets import set_status
from hol2lfd_qt.gui.workers import make_job


class ShtPlanning:
    """The object and the plan of the SHT page (see the module docstring)."""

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
