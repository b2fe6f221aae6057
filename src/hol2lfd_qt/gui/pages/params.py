"""Parameters page: the sweep (θ, φ, N_h, N_v, z, ψ, method, view, colour) and its live
validation: each view's aperture footprint over the hologram thumbnail, failing views marked,
the largest valid angle offered."""

from __future__ import annotations

from dataclasses import fields as dataclass_fields

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
)

from hol2lfd_qt.app.devices import device_sweep_defaults
from hol2lfd_qt.app.synth import scaled_distance
from hol2lfd_qt.app.views import SweepParams, check_sweep
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.models import hologram_thumbnail
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.pages.param_fields import CHOICE_LABELS, sweep_fields, widgets_for
from hol2lfd_qt.gui.pages.param_nrsh13 import NRSH13Box
from hol2lfd_qt.gui.widgets import ImageView, combo, error_label, set_status
from hol2lfd_qt.lgp.models import get_model

ENGINES = CHOICE_LABELS["engine"]
VIEWS = CHOICE_LABELS["view"]
#: what the page starts with where the table has no default (the demo scene's distance)
GUI_DEFAULTS = {"distance_m": 1.7e-3}
#: the fields the page lays out by hand (the others follow in the table's order)
LAID_OUT = ("distance_m", "h_range_deg", "v_range_deg", "cols", "rows", "aperture_deg",
            "view", "engine", "skip_out_of_bounds")  # fmt: skip
COLOURS = [("RGB", "rgb"), ("red only", "R"), ("green only", "G"), ("blue only", "B")]


def view_windows(check) -> list[tuple[int, object, bool, str]]:
    """(index, window or None, valid, reason) for every view of a SweepCheck."""
    out = []
    for i, v in enumerate(check.views):
        window = getattr(v, "window", None)
        valid = bool(getattr(v, "valid", window is None or getattr(window, "valid", True)))
        reason = getattr(v, "reason", "") or (getattr(window, "reason", "") if window else "")
        out.append((getattr(v, "index", i), window, valid, reason or ""))
    return out


def ranges_text(indices: list[int]) -> str:
    """``[0, 1, 2, 5]`` → ``"0–2, 5"``."""
    if not indices:
        return ""
    parts, start, prev = [], indices[0], indices[0]
    for i in indices[1:] + [None]:
        if i is not None and i == prev + 1:
            prev = i
            continue
        parts.append(f"{start}" if start == prev else f"{start}–{prev}")
        if i is not None:
            start = prev = i
    return ", ".join(parts)


ZERO_DISTANCE = (
    "distance z = 0 reconstructs the hologram plane itself (the views would be noise): "
    "set the object's distance (Autofocus on the Preview page finds it)"
)


def reversed_ranges(params) -> str:
    """A warning when a range runs backwards (min above max): the views would come in
    the reverse order on the display; empty when both run forwards."""
    out = []
    for sym, (lo, hi) in (("θ", params.h_range_deg), ("φ", params.v_range_deg)):
        if lo > hi:
            out.append(f"{sym} runs backwards ({lo:g}° to {hi:g}°): the views come in reverse "
                       f"order on the display; swap the two {sym} values")  # fmt: skip
    return "; ".join(out)


def _row(*widgets) -> QHBoxLayout:
    row = QHBoxLayout()
    for w in widgets:
        row.addWidget(w)
    row.addStretch(1)
    return row


class ParamsPage(Page):
    key = "params"
    title = "Parameters"
    #: (ok_to_run, message) after every validation (also the model's "validity" event)
    validity = Signal(bool, str)

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        self._exact: dict[str, tuple[float, float]] = {}  # field -> (shown, exact SI value)
        self._own: set[str] = set()  # "views", "cone": set by the person (a model keeps them)
        lay = self.scroll_layout()
        row = QHBoxLayout()
        lay.addLayout(row, 1)
        left = QVBoxLayout()
        row.addLayout(left, 2)
        left.addWidget(self._sweep_box())
        self.status = error_label()
        self.status.setObjectName("validation")
        left.addWidget(self.status)
        self.fix_button = QPushButton("Use the largest valid angle")
        self.fix_button.setObjectName("use_max_angle")
        self.fix_button.setVisible(False)
        left.addWidget(self.fix_button)
        self.nrsh13 = NRSH13Box()
        left.addWidget(self.nrsh13)
        left.addStretch(1)
        row.addLayout(self._footprint_column(), 3)
        self._thumb_step = 1
        self._max_angle = None
        self.ok = False
        self._connect()
        self._restore()
        self._changed()

    # -- building -------------------------------------------------------------------------
    def _sweep_box(self) -> QGroupBox:
        """The sweep's fields, one widget per field of the parameter table
        (:mod:`~hol2lfd_qt.gui.pages.param_fields`: the table's bounds, labels and help)."""
        box = QGroupBox("Sweep")
        form = QFormLayout(box)
        self.fields = {f.name: widgets_for(f) for f in sweep_fields()}
        self.field_defs = {f.name: f for f in sweep_fields()}
        w = self.fields
        self.theta_min, self.theta_max = w["h_range_deg"]
        self.phi_min, self.phi_max = w["v_range_deg"]
        (self.cols,), (self.rows,) = w["cols"], w["rows"]
        (self.distance,), (self.aperture,) = w["distance_m"], w["aperture_deg"]
        self.distance.setValue(GUI_DEFAULTS["distance_m"] * 1e3)
        (self.engine,), (self.view,) = w["engine"], w["view"]
        (self.skip,) = w["skip_out_of_bounds"]
        self.colour = combo("colour", COLOURS)
        self.n_label = QLabel()
        self.device_label = QLabel()
        self.device_label.setObjectName("device_model")
        self.device_label.setWordWrap(True)
        form.addRow("Display:", self.device_label)
        form.addRow("θ horizontal:", _row(self.theta_min, QLabel("to"), self.theta_max))
        form.addRow("φ vertical:", _row(self.phi_min, QLabel("to"), self.phi_max))
        form.addRow("Views N_h × N_v:", _row(self.cols, QLabel("×"), self.rows, self.n_label))
        form.addRow("Distance z:", self.distance)
        form.addRow("Aperture ψ:", self.aperture)
        form.addRow("Method:", self.engine)
        form.addRow("View model:", self.view)
        form.addRow("Colour:", self.colour)
        form.addRow(self.skip)
        self.extra_fields = [n for n in self.fields if n not in LAID_OUT]
        for name in self.extra_fields:  # the table's other fields, in its order
            f, ws = self.field_defs[name], self.fields[name]
            if f.kind == "bool":
                form.addRow(ws[0])
            else:
                form.addRow(f"{f.label}:", _row(*ws) if len(ws) > 1 else ws[0])
        return box

    def _footprint_column(self) -> QVBoxLayout:
        right = QVBoxLayout()
        self.legend = QLabel(
            "Aperture footprints over the hologram: "
            "<span style='color:#3c3'>■</span> fits, "
            "<span style='color:#e33'>■</span> falls outside"
        )
        self.legend.setTextFormat(Qt.TextFormat.RichText)
        self.legend.setWordWrap(True)
        right.addWidget(self.legend)
        self.footprints = ImageView(placeholder="load a hologram to see the apertures")
        right.addWidget(self.footprints, 1)
        return right

    def _connect(self) -> None:
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(120)
        self._timer.timeout.connect(self.validate)
        for w in (
            self.theta_min,
            self.theta_max,
            self.phi_min,
            self.phi_max,
            self.distance,
            self.aperture,
            self.cols,
            self.rows,
        ):
            w.valueChanged.connect(self._changed)
        for w in (self.engine, self.view, self.colour):
            w.currentIndexChanged.connect(self._changed)
        self.skip.toggled.connect(self._changed)
        for name in self.extra_fields:
            for w in self.fields[name]:
                sig = w.toggled if isinstance(w, QCheckBox) else getattr(
                    w, "valueChanged", getattr(w, "currentIndexChanged", None))  # fmt: skip
                sig.connect(self._changed)
        for group, spins in (
            ("views", (self.cols, self.rows)),
            ("cone", (self.theta_min, self.theta_max)),
        ):
            for w in spins:
                w.valueChanged.connect(lambda _v, g=group: self._own.add(g))
        self.fix_button.clicked.connect(self.use_max_angle)
        self.view.activated.connect(self._view_picked)
        self.model.on("preset", self._preset_changed)
        self.model.on("hologram", self._hologram_changed)
        self.model.on("hologram", lambda h: self.nrsh13.show_for(h, self.model.config))
        self.model.on("device", self.device_changed)
        self._show_device(self.model.device)

    def _view_picked(self, _index: int) -> None:
        """NRSH orthographic picked by the person: its views are NRSH's on the reference
        engine (what ``--engine auto`` runs), so Method says so (issue 26, 5)."""
        if self.view.currentData() == "nrsh-orthographic":
            self._set_combo(self.engine, "reference")

    # -- the display's model --------------------------------------------------------------
    def _show_device(self, key) -> None:
        if not key:
            self.device_label.setText("Portrait layout (420 × 560 tiles)")
            self.device_label.setToolTip("pick another model on the Display page")
            return
        m = get_model(key)
        q = m.quilt
        self.device_label.setText(
            f"{m.name}: {q.cols}×{q.rows} views, {m.view_cone_deg:g}° cone; "
            f"quilt {q.width} × {q.height}, aspect {q.aspect:.4g}"
        )
        self.device_label.setToolTip(f"{m.name} picked or connected on the Display page")

    def device_changed(self, key) -> None:
        """The display's model changed: show it, and put its view count and view cone
        into the sweep fields the person has not set by hand (a preset's values are not
        the person's: the model's win, as with ``--preset … --device``)."""
        self._show_device(key)
        if not key:
            return

        d = device_sweep_defaults(key)
        spins = (self.cols, self.rows, self.theta_min, self.theta_max)
        for w in spins:
            w.blockSignals(True)
        if "views" not in self._own:
            self.cols.setValue(d["cols"])
            self.rows.setValue(d["rows"])
        if "cone" not in self._own:
            self._put(self.theta_min, d["h_range_deg"][0])
            self._put(self.theta_max, d["h_range_deg"][1])
        for w in spins:
            w.blockSignals(False)
        kept = [t for g, t in (("views", f"{self.cols.value()} × {self.rows.value()} views"),
                               ("cone", f"θ {self.theta_min.value():g}° to "
                                        f"{self.theta_max.value():g}°")) if g in self._own]  # fmt: skip
        if kept:
            self.device_label.setText(self.device_label.text() + "; your " + " and ".join(kept)
                                      + " are kept (set by hand)")  # fmt: skip
        self._changed()

    def apply_distance(self, distance_m: float) -> None:
        """Put ``distance_m`` (metres) into the distance field (autofocus's Apply)."""
        self._put(self.distance, distance_m, 1e3)
        self.validate()

    # -- filling ------------------------------------------------------------------------
    def set_params(self, params, colour: str | None = None) -> None:
        """Fill every field from a SweepParams (a preset, saved settings)."""
        widgets = (
            self.theta_min,
            self.theta_max,
            self.phi_min,
            self.phi_max,
            self.cols,
            self.rows,
            self.distance,
            self.aperture,
        )
        for w in widgets:
            w.blockSignals(True)
        self._put(self.theta_min, params.h_range_deg[0])
        self._put(self.theta_max, params.h_range_deg[1])
        self._put(self.phi_min, params.v_range_deg[0])
        self._put(self.phi_max, params.v_range_deg[1])
        self.cols.setValue(params.cols)
        self.rows.setValue(params.rows)
        self._put(self.distance, params.distance_m, 1e3)
        self._put(self.aperture, params.aperture_deg)
        for w in widgets:
            w.blockSignals(False)
        self._set_combo(self.engine, params.engine)
        self._set_combo(self.view, params.view)
        if colour is not None:
            self._set_combo(self.colour, colour)
        self.skip.setChecked(params.skip_out_of_bounds)
        for name in self.extra_fields:
            if hasattr(params, name):
                self._set_extra(name, getattr(params, name))
        self._changed()

    def _set_extra(self, name: str, value) -> None:
        ws = self.fields[name]
        if isinstance(ws[0], QCheckBox):
            ws[0].setChecked(bool(value))
        elif isinstance(ws[0], QComboBox):
            self._set_combo(ws[0], value)
        else:
            for w, v in zip(ws, value if len(ws) > 1 else (value,), strict=True):
                self._put(w, v)

    def _extra_value(self, name: str):
        ws = self.fields[name]
        if isinstance(ws[0], QCheckBox):
            return ws[0].isChecked()
        if isinstance(ws[0], QComboBox):
            return ws[0].currentData()
        vals = tuple(self._get(w) for w in ws)
        return vals if len(ws) > 1 else vals[0]

    @staticmethod
    def _set_combo(combo: QComboBox, value) -> None:
        i = combo.findData(value)
        if i >= 0:
            combo.setCurrentIndex(i)

    def _preset_changed(self, preset) -> None:
        if preset is not None:
            self._own.clear()  # the preset's sweep, then the display model's views/cone
            self.set_params(preset.sweep, preset.colour)
            if self.model.device:
                self.device_changed(self.model.device)

    def _hologram_changed(self, holo) -> None:
        if holo is None:
            self.footprints.set_image(None)
            return
        if self.model.preset is None and not self.settings.get("params/last"):
            self._put(self.distance, scaled_distance(holo.shape[1], pitch_m=holo.pitch[0]), 1e3)
        thumb, self._thumb_step = hologram_thumbnail(holo, 384)
        self.footprints.set_image(thumb, fit=True)
        self._changed()

    def _put(self, spin, value: float, factor: float = 1.0) -> None:
        """Show ``value`` (SI units × ``factor``) in ``spin`` and remember it exactly: the
        box shows a few decimals, but a preset's value must reach the computation unrounded
        (the same quilt bytes as the CLI) until the person edits the field."""
        spin.setValue(value * factor)
        self._exact[spin.objectName()] = (spin.value(), float(value))

    def _get(self, spin, factor: float = 1.0) -> float:
        """The value of ``spin`` in SI units: the exact value put there while it shows."""
        shown, exact = self._exact.get(spin.objectName(), (None, 0.0))
        if shown is not None and spin.value() == shown:
            return exact
        return spin.value() / factor

    # -- reading ------------------------------------------------------------------------
    def params(self):
        """The SweepParams of the fields (raises ParameterError when a value is wrong)."""

        sweep_attrs = {f.name for f in dataclass_fields(SweepParams)}
        return SweepParams(
            distance_m=self._get(self.distance, 1e3),
            h_range_deg=(self._get(self.theta_min), self._get(self.theta_max)),
            v_range_deg=(self._get(self.phi_min), self._get(self.phi_max)),
            cols=self.cols.value(),
            rows=self.rows.value(),
            aperture_deg=self._get(self.aperture),
            view=self.engine_view()[1],
            engine=self.engine_view()[0],
            skip_out_of_bounds=self.skip.isChecked(),
            **{n: self._extra_value(n) for n in self.extra_fields if n in sweep_attrs},
        )

    def engine_view(self) -> tuple[str, str]:
        return self.engine.currentData(), self.view.currentData()

    @property
    def colour_value(self) -> str:
        return self.colour.currentData()

    def _changed(self, *_):
        self.n_label.setText(f"= {self.cols.value() * self.rows.value()} views")
        self._timer.start()

    # -- validation ---------------------------------------------------------------------
    def validate(self) -> bool:
        """Build the SweepParams, check every aperture, draw the footprints; emits validity."""
        self._timer.stop()
        self.footprints.clear_overlays()
        self.fix_button.setVisible(False)
        try:
            params = self.params()
        except Hol2LFDError as err:
            return self._result(False, str(err), "error")
        self.model.set_params(params, self.colour_value)
        holo = self.model.hologram
        if holo is None:
            return self._result(False, "load a hologram first (Input page)", "plain")
        if params.distance_m == 0:
            return self._result(False, ZERO_DISTANCE, "error")

        holo_c, _ = self.model.colour_inputs()
        try:
            check = check_sweep(holo_c, params)
        except Hol2LFDError as err:
            return self._result(False, str(err), "error")
        self.model.set_check(check)
        views = view_windows(check)
        self._draw(views)
        bad = [i for i, _w, ok, _r in views if not ok]
        self._max_angle = getattr(check, "max_angle_deg", None)
        order = reversed_ranges(params)
        if not bad:
            msg = f"all {len(views)} views fit in the hologram"
            return self._result(
                True, f"{msg}; {order}" if order else msg, "warn" if order else "info"
            )
        reasons = {r for _i, _w, ok, r in views if not ok and r}
        msg = (
            f"{len(bad)} of {len(views)} views fall outside the hologram (views "
            f"{ranges_text(bad)})" + (f": {sorted(reasons)[0]}" if reasons else "")
        )
        if self._max_angle is not None:
            msg += f". Largest angle that fits: {self._max_angle:.2f}°"
            self.fix_button.setText(f"Use the largest valid angle (±{self._max_angle:.2f}°)")
            self.fix_button.setVisible(True)
        if order:
            msg += f"; {order}"
        if params.skip_out_of_bounds:
            if len(bad) == len(views):
                return self._result(False, msg + ". No view fits.", "error")
            return self._result(
                True, msg + f"; they will be skipped ({len(views) - len(bad)} rendered).", "warn"
            )
        return self._result(False, msg + ". Fix the angles or tick 'Skip'.", "error")

    def _result(self, ok: bool, msg: str, kind: str) -> bool:
        self.ok = ok
        set_status(self.status, msg, kind)
        self.model.set_validity(ok, msg)
        self.validity.emit(ok, msg)
        return ok

    def _draw(self, views) -> None:
        s = float(self._thumb_step)
        for _i, window, ok, _r in views:
            if window is None:
                continue
            x0, x1 = window.first_col / s, (window.last_col + 1) / s
            y0, y1 = window.first_row / s, (window.last_row + 1) / s
            self.footprints.add_rect(
                x0,
                y0,
                x1 - x0,
                y1 - y0,
                "#3c3" if ok else "#e33",
                width=1.5 if ok else 2.5,
                fill_alpha=0 if ok else 40,
            )

    def use_max_angle(self) -> None:
        m = self._max_angle
        if m is None:
            return
        m = abs(m)
        mv = getattr(self.model.check, "max_v_angle_deg", None)
        mv = abs(mv) if mv is not None else m
        # the spin boxes show 2 decimals: round towards zero so the shown value still fits
        m, mv = (int(x * 100) / 100 for x in (m, mv))
        # θ: both ends to ±m (issue 26, 7: not only the end that was out), in the range's
        # own direction; φ only where it was out (a horizontal-only sweep stays so)
        sign = -1.0 if self.theta_min.value() > self.theta_max.value() else 1.0
        self.theta_min.setValue(-sign * m)
        self.theta_max.setValue(sign * m)
        self.phi_min.setValue(max(self.phi_min.value(), -mv))
        self.phi_max.setValue(min(self.phi_max.value(), mv))
        self.validate()

    # -- settings -----------------------------------------------------------------------
    def _restore(self) -> None:
        d = self.settings.get("params/last")
        if not isinstance(d, dict) or "sweep" not in d:
            return

        try:
            params = SweepParams.from_dict(d["sweep"])
        except (Hol2LFDError, TypeError, KeyError, ValueError) as err:
            self.log(f"saved sweep parameters not used: {err}", "warning")
            return
        self.set_params(params, d.get("colour", "rgb"))
        own = d.get("own", [])  # the fields the person had set keep winning over a model
        self._own = {g for g in own if g in ("views", "cone")} if isinstance(own, list) else set()

    def save_settings(self) -> None:
        try:
            params = self.params()
        except Hol2LFDError as err:  # a value the user left invalid: keep the last good one
            self.log(f"sweep parameters not saved: {err}", "warning")
            return
        self.settings.set(
            "params/last",
            {"sweep": params.to_dict(), "colour": self.colour_value, "own": sorted(self._own)},
        )
