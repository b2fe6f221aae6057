"""The Parameters page's "NRSH 13 steps" box (issue 23, item 3): read-only rows of the
steps the loaded hologram's family and config make NRSH 13 take beyond the BCOM path —
DC filter, twin filter, colour alignment, binary pre-filter, on-axis conversion, the
low-resolution mode — and which engine runs them (``app.nrsh13``: ``steps_for`` and
``reference_reason``); then the NRSH 13 fields of the field table (resize_fun, target_res,
clip_min, clip_max: ``app.nrsh13.NRSH13_FIELDS``), shown read-only: they are run options
of ``hol2lfd render`` / ``nrsh-run``, not parameters of the sweep this page builds."""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFormLayout, QGroupBox, QLabel

from hol2lfd_qt.app import nrsh13
from hol2lfd_qt.app.nrsh13 import NRSH13_FIELDS

#: the step rows, in the order of NRSH's pipeline
STEP_ROWS = (
    "Binary pre-filter",
    "On-axis conversion",
    "DC filter",
    "Colour alignment",
    "Twin filter",
    "DR / target res",
    "Engine",
)
NOT_USED = "not used"


def step_texts(hologram, config) -> dict[str, str]:
    """The text of each step row for ``hologram`` (its family) and ``config``; raises
    the NRSH validation errors (ParameterError) unchanged."""

    s = nrsh13.steps_for(hologram, config)
    rows = dict.fromkeys(STEP_ROWS, NOT_USED)
    if s.binary:
        norm = f", reffronorm {', '.join(f'{x:g}' for x in s.reffronorm)}" if s.reffronorm else ""
        rows["Binary pre-filter"] = f"on (offaxisfilter {s.offaxisfilter}{norm})"
    if s.on_axis:
        rows["On-axis conversion"] = "on (WUT on-axis → off-axis)"
    if s.wut:
        rows["DC filter"] = f"{s.dc_filter_type}, size {s.dc_filter_size:g}"
        if getattr(hologram, "channels", 1) == 3:
            r, g = (", ".join(f"{x:g}" for x in v) for v in (s.shift_yx_r, s.shift_yx_g))
            rows["Colour alignment"] = f"shift_yx_r ({r}) m, shift_yx_g ({g}) m"
        if s.img_flt:
            rows["Twin filter"] = f"img_flt {s.img_flt}"
    if s.lowresmode != "disable":
        rows["DR / target res"] = s.lowresmode
    why = nrsh13.reference_reason(s)
    rows["Engine"] = why if why is not None else "any (the BCOM path: the fast engine runs it)"
    if s.tag and why is None:
        rows["Engine"] += f"; dataset {s.tag}"
    return rows


class NRSH13Box(QGroupBox):
    """The read-only NRSH 13 rows (see the module docstring)."""

    def __init__(self, parent=None):
        super().__init__("NRSH 13 steps (from the family and config; read-only)", parent)
        self.setObjectName("nrsh13")
        form = QFormLayout(self)
        form.setLabelAlignment(Qt.AlignmentFlag.AlignRight)
        self.labels: dict[str, QLabel] = {}
        for key in STEP_ROWS:
            self.labels[key] = self._row(form, key)

        self.fields = {f.name: f for f in NRSH13_FIELDS}
        for f in NRSH13_FIELDS:
            lab = self._row(form, f"{f.label} ({f.name})")
            lab.setToolTip(f"{f.help} — a run option of hol2lfd render {f.flag}, not of the sweep")
            self.labels[f.name] = lab
        self.show_for(None, None)

    @staticmethod
    def _row(form: QFormLayout, text: str) -> QLabel:
        lab = QLabel("—")
        lab.setWordWrap(True)
        lab.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        form.addRow(text + ":", lab)
        return lab

    def show_for(self, hologram, config) -> None:
        """Fill the rows for the loaded hologram and config (— before one is loaded)."""
        if hologram is None or config is None:
            texts = dict.fromkeys(STEP_ROWS, "—")
        else:
            try:
                texts = step_texts(hologram, config)
            except Exception as err:  # noqa: BLE001 - NRSH's own validation: shown, one line
                texts = dict.fromkeys(STEP_ROWS, "—")
                texts["Engine"] = f"NRSH 13 refuses this: {err}"
        for key, text in texts.items():
            self.labels[key].setText(text)
        extra = getattr(config, "extra", {}) or {}
        for name in self.fields:
            v = extra.get(name)
            shown = "not set (NRSH's default)" if v is None else str(v)
            self.labels[name].setText(f"{shown} — render / nrsh-run option, not the sweep's")
