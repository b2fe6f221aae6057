"""The Parameters page's input widgets, made from the one parameter table.

Every sweep parameter of :data:`hol2lfd_qt.app.fields.SWEEP_FIELDS` gets its widget here
with the table's bounds (:func:`~hol2lfd_qt.app.fields.spin_range`), label and help, so
the page refuses what the CLI, the preset checker and ``SweepParams`` refuse: a spin box
for a number (a pair: two, "min to max"), a check box for a switch, a drop-down for a
choice. :data:`SHOWN` says how the page shows a quantity unlike the table's unit (the
distance in millimetres); :data:`CHOICE_LABELS` the words of a choice's values. A field
added to the table appears on the page with no change here.
"""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtWidgets import QCheckBox

import hol2lfd_qt.app.fields as table
from hol2lfd_qt.app.fields import SWEEP_FIELDS, Field, flag_help, spin_range
from hol2lfd_qt.gui.widgets import combo, double_spin, int_spin

#: field name -> (factor from the table's unit, suffix, extra decimals) where shown otherwise
SHOWN = {"distance_m": (1e3, " mm", 2)}
_SUFFIX = {"deg": " °", "m": " m", "px": " px"}
#: the words of a choice's values (a value not named here shows as itself)
CHOICE_LABELS = {
    "engine": [("fast", "fast"), ("NRSH-exact (reference)", "reference")],
    "view": [
        ("perspective (NRSH default)", "perspective"),
        ("orthographic", "orthographic"),
        ("NRSH orthographic", "nrsh-orthographic"),
    ],
}
#: the object names the page's widgets had (tests, settings and screenshots use them)
OBJECT_NAMES = {
    "distance_m": ("distance_mm",),
    "h_range_deg": ("theta_min", "theta_max"),
    "v_range_deg": ("phi_min", "phi_max"),
    "aperture_deg": ("aperture",),
    "skip_out_of_bounds": ("skip",),
}


@dataclass(frozen=True)
class Shown:
    """How one table field is shown: ``factor`` × the table's value, with ``suffix``."""

    factor: float = 1.0
    suffix: str = ""
    decimals: int = 0


def shown(f: Field) -> Shown:
    """The factor, suffix and decimals the page shows field ``f`` with."""
    factor, suffix, extra = SHOWN.get(f.name, (1.0, _SUFFIX.get(f.unit, ""), 0))
    _lo, _hi, _step, dec = spin_range(f.name)
    return Shown(factor, suffix, dec + extra)


def spin_bounds(f: Field) -> tuple[float, float]:
    """(lo, hi) the spin box of ``f`` allows, in the shown unit."""
    lo, hi, _step, _dec = spin_range(f.name)
    s = shown(f)
    return lo * s.factor, hi * s.factor


def spin_for(f: Field, name: str, value):
    """One spin box of number field ``f`` (object name ``name``), showing ``value`` (in
    the table's unit), with the table's bounds, step and help."""
    lo, hi = spin_bounds(f)
    _lo, _hi, step, _dec = spin_range(f.name)
    s = shown(f)
    if f.kind == "int" or (f.kind == "pair" and isinstance(f.default[0], int)):
        w = int_spin(name, int(lo), int(hi), int(value if value is not None else lo))
    else:
        start = (value if value is not None else 0.0) * s.factor
        w = double_spin(name, lo, hi, start, decimals=s.decimals, step=step * s.factor,
                        suffix=s.suffix)  # fmt: skip
    w.setToolTip(flag_help(f))
    return w


def widgets_for(f: Field):
    """The widget(s) of field ``f``: a tuple (two spin boxes for a pair)."""
    names = OBJECT_NAMES.get(f.name, (f.name,) if f.kind != "pair" else (f"{f.name}_min",
                                                                          f"{f.name}_max"))  # fmt: skip
    if f.kind == "pair":
        return tuple(spin_for(f, n, v) for n, v in zip(names, f.default, strict=True))
    if f.kind == "bool":
        box = QCheckBox(f.help[:1].upper() + f.help[1:] if f.help else f.label)
        box.setObjectName(names[0])
        box.setChecked(bool(f.default))
        box.setToolTip(flag_help(f))
        return (box,)
    if f.kind == "choice":
        items = CHOICE_LABELS.get(f.name, [(c, c) for c in f.choices])
        w = combo(names[0], items)
        w.setToolTip(flag_help(f))
        i = w.findData(f.default)
        if i >= 0:
            w.setCurrentIndex(i)
        return (w,)
    return (spin_for(f, names[0], f.default),)


def sweep_fields() -> tuple[Field, ...]:
    """The table's sweep fields (looked up when called: a test may add one)."""

    return tuple(getattr(table, "SWEEP_FIELDS", SWEEP_FIELDS))
