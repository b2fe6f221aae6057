"""The parameter table: every sweep and view parameter defined once (name, unit, bounds,
default, label, help).

The CLI's flags (:func:`hol2lfd_qt.app.fields.add_flag`), the preset and job-file checker
(:func:`hol2lfd_qt.app.recipe.sweep_from_table`), :class:`~hol2lfd_qt.optics.params.SweepParams`,
the aperture kernels and the GUI's spin boxes all read their limits and their error text
from here, so a value refused in one place is refused with the same words in every other.

The bounds, one per quantity (they used to disagree between the GUI, the checker, the
sweep and the kernels):

========================  =============================  ==================================
field                     bounds                         why
========================  =============================  ==================================
``distance_m``            −1000 ≤ z ≤ 1000 m             any bench; NRSH's sign convention
``h_range_deg``           −89 < θ < 89 degrees           tan θ finite and the window small
``v_range_deg``           −89 < φ < 89 degrees           as θ
``h_angle_deg``           −89 < θ < 89 degrees           one view's θ (render)
``v_angle_deg``           −89 < φ < 89 degrees           one view's φ (render)
``h_pos`` / ``v_pos``     −1 ≤ h, v ≤ 1                  NRSH's pixel-mode position
``cols`` / ``rows``       1 ≤ n ≤ 256                    the quilt's tiles
``aperture_deg``          0 ≤ ψ < 89 degrees             0: the whole hologram
``aperture_rows/cols``    1 ≤ n ≤ 65536 samples          NRSH's pixel-mode window
========================  =============================  ==================================

Adding a parameter: add a :class:`Field` to :data:`SWEEP_FIELDS` (and the same-named field
to ``SweepParams``); its flag, its preset key, its check and its spin box follow.

>>> FIELDS["aperture_deg"].check(6)
6.0
>>> FIELDS["aperture_deg"].expected()
'a number of degrees, 0 <= x < 89'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hol2lfd_qt.errors import ConfigError, ParameterError

#: The view models and the engines (``auto`` is resolved by ``resolve_engine``).
VIEW_MODELS = ("perspective", "orthographic", "nrsh-orthographic")
ENGINES = ("reference", "fast")
ENGINE_CHOICES = ("auto", *ENGINES)
#: Autofocus sharpness metrics (:func:`hol2lfd_qt.optics.focus.sharpness`).
FOCUS_METRICS = ("tenengrad", "variance", "concentration")

_UNIT_WORDS = {"m": "metres", "deg": "degrees", "px": "samples", "": ""}


def _show(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


@dataclass(frozen=True)
class Field:
    """One parameter: what it is called, measured in, bounded by, and how it is shown.

    Parameters
    ----------
    name : str
        The key everywhere: the ``SweepParams`` field, the preset/job-file key, JSON.
    kind : str
        ``float``, ``int``, ``bool``, ``choice`` or ``pair`` (two floats, (min, max)).
    default : object
        The value when none is given (``None``: required).
    label : str
        The GUI's label.
    help : str
        One line for ``--help`` and the GUI's tooltip.
    unit : str
        ``m``, ``deg``, ``px`` or ``""``.
    lo, hi : float or None
        Bounds (``None``: unbounded on that side).
    lo_open, hi_open : bool
        Whether a bound itself is excluded.
    choices : tuple of str
        The words a ``choice`` takes.
    flag : str or None
        The CLI flag (``--aperture``).
    metavar : str or tuple or None
        The flag's placeholder(s) in ``--help``.
    step, decimals : float, int
        The GUI spin box's step and shown decimals.
    """

    name: str
    kind: str
    default: Any
    label: str
    help: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    flag: str | None = None
    metavar: str | tuple[str, ...] | None = None
    step: float = 1.0
    decimals: int = 0

    # -- text ---------------------------------------------------------------------------
    def bounds(self) -> str:
        """The bounds as ``lo <= x < hi`` (``""`` when unbounded).

        >>> FIELDS["cols"].bounds()
        '1 <= x <= 256'

        Returns
        -------
        str
        """
        parts = []
        if self.lo is not None:
            parts.append(f"{self.lo:g} {'<' if self.lo_open else '<='} ")
        parts.append("x")
        if self.hi is not None:
            parts.append(f" {'<' if self.hi_open else '<='} {self.hi:g}")
        return "".join(parts) if len(parts) > 1 else ""

    def expected(self) -> str:
        """What a valid value is, in words (the start of every error about this field).

        Returns
        -------
        str
            e.g. ``a number of degrees, 0 <= x < 89``.
        """
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        what = {"int": "an integer", "float": "a number", "pair": "(min, max)"}[self.kind]
        unit = _UNIT_WORDS.get(self.unit, self.unit)
        if unit and self.kind != "int":
            what += f" of {unit}" if self.kind == "float" else f" in {unit}"
        b = self.bounds()
        return f"{what}, {b}" if b else what

    # -- checks -------------------------------------------------------------------------
    def in_bounds(self, x: float) -> bool:
        """Whether the number ``x`` is within the bounds.

        Parameters
        ----------
        x : float
            The number.

        Returns
        -------
        bool
        """
        if self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo)):
            return False
        return not (self.hi is not None and (x > self.hi or (self.hi_open and x == self.hi)))

    def check(
        self,
        value: Any,
        *,
        where: str | None = None,
        path: str | Path | None = None,
        error: type = ParameterError,
    ):
        """``value`` checked against this field, normalised (float, int, tuple of floats).

        Parameters
        ----------
        value : object
            The value (a number, a bool, a word, a pair).
        where : str, optional
            The name the error gives (a flag, a dotted preset key); default :attr:`name`.
        path : path, optional
            The document the value came from (for ``ConfigError`` subclasses).
        error : type
            The error raised: ``ParameterError`` (run parameters, flags) or a
            ``ConfigError`` subclass such as ``PresetError`` (documents).

        Returns
        -------
        object
            The value as the field keeps it.

        Raises
        ------
        ParameterError or error
            ``"<where>: expected <what>, got <value>"``; the same text on every route.
        """
        try:
            return self._normalise(value)
        except (TypeError, ValueError, OverflowError):
            pass
        msg = f"expected {self.expected()}, got {_show(value)}"
        if issubclass(error, ConfigError):
            raise error(msg, path=path, field=where or self.name)
        raise error(msg, field=where or self.name)

    def _normalise(self, value: Any):
        """The normalised value; TypeError/ValueError when it is not valid."""
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise TypeError
            return value
        if self.kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                raise ValueError
            return value
        if self.kind == "pair":
            if isinstance(value, str | bytes) or len(value) != 2:
                raise ValueError
            return tuple(self._number(v) for v in value)
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int | float) or int(value) != value:
                raise TypeError
            if not self.in_bounds(int(value)):
                raise ValueError
            return int(value)
        return self._number(value)

    def _number(self, value: Any) -> float:
        import numbers

        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError
        x = float(value)
        if not math.isfinite(x) or not self.in_bounds(x):
            raise ValueError
        return x


def _angle_pair(name: str, axis: str, default, flag: str) -> Field:
    return Field(
        name,
        "pair",
        default,
        label=f"{axis} angles",
        help=f"{axis.lower()} angle range (min, max) in degrees",
        unit="deg",
        lo=-89.0,
        hi=89.0,
        lo_open=True,
        hi_open=True,
        flag=flag,
        metavar=("MIN", "MAX"),
        step=0.5,
        decimals=2,
    )


def _angle(name: str, axis: str, sign: str, flag: str) -> Field:
    return Field(
        name,
        "float",
        0.0,
        label=f"{axis} angle",
        help=f"{axis.lower()} view angle in degrees, positive {sign} (default 0)",
        unit="deg",
        lo=-89.0,
        hi=89.0,
        lo_open=True,
        hi_open=True,
        flag=flag,
        metavar="DEG",
        step=0.5,
        decimals=2,
    )


def _position(name: str, axis: str, flag: str) -> Field:
    return Field(
        name,
        "float",
        0.0,
        label=f"{axis} position",
        help=f"pixel-mode aperture: {axis.lower()} window position in [-1, 1] (default 0)",
        lo=-1.0,
        hi=1.0,
        flag=flag,
        metavar="POS",
        step=0.05,
        decimals=3,
    )


def _count(name: str, what: str, default: int, flag: str, metavar: str) -> Field:
    return Field(
        name, "int", default, label=what.capitalize(), help=f"quilt {what}", lo=1, hi=256,
        flag=flag, metavar=metavar,
    )  # fmt: skip


def _switch(name: str, label: str, help: str, flag: str) -> Field:
    return Field(name, "bool", False, label=label, help=help, flag=flag)


#: The sweep's parameters, in ``SweepParams`` order (presets' ``[sweep]`` keys).
SWEEP_FIELDS: tuple[Field, ...] = (
    Field(
        "distance_m",
        "float",
        None,
        label="Distance z",
        help="reconstruction distance z in metres (NRSH sign: BCOM scenes at z > 0)",
        unit="m",
        lo=-1000.0,
        hi=1000.0,
        flag="--distance",
        metavar="M",
        step=1e-4,
        decimals=6,
    ),
    _angle_pair("h_range_deg", "Horizontal", (-20.0, 20.0), "--h-range"),
    _angle_pair("v_range_deg", "Vertical", (0.0, 0.0), "--v-range"),
    _count("cols", "columns", 8, "--cols", "N_h"),
    _count("rows", "rows", 6, "--rows", "N_v"),
    Field(
        "aperture_deg",
        "float",
        6.0,
        label="Aperture ψ",
        help="synthetic-aperture half-angle in degrees (0 = the whole hologram)",
        unit="deg",
        lo=0.0,
        hi=89.0,
        hi_open=True,
        flag="--aperture",
        metavar="DEG",
        step=0.5,
        decimals=2,
    ),
    Field(
        "view",
        "choice",
        "perspective",
        label="View model",
        help="view model (default perspective)",
        choices=VIEW_MODELS,
        flag="--view",
    ),
    Field(
        "engine",
        "choice",
        "auto",
        label="Engine",
        help="auto = fast (reference for nrsh-orthographic and pixel-mode apertures)",
        choices=ENGINE_CHOICES,
        flag="--engine",
    ),
    _switch(
        "grid", "2D grid", "2D grid: θ over columns, φ over rows (default: one sweep)", "--grid"
    ),  # fmt: skip
    _switch(
        "skip_out_of_bounds",
        "Skip views outside",
        "skip views whose aperture leaves the hologram instead of failing",
        "--skip-out-of-bounds",
    ),
    _switch(
        "float64_phase",
        "float64 phase",
        "ASM phase in float64 instead of NRSH's float32",
        "--float64-phase",
    ),
)

#: One view's own parameters (``render``): where it looks from, and a pixel aperture.
VIEW_FIELDS: tuple[Field, ...] = (
    _angle("h_angle_deg", "Horizontal", "to the right", "--h-angle"),
    _angle("v_angle_deg", "Vertical", "up", "--v-angle"),
    _position("h_pos", "Horizontal", "--h-pos"),
    _position("v_pos", "Vertical", "--v-pos"),
    Field(
        "aperture_px",
        "int",
        None,
        label="Aperture (samples)",
        help="pixel-mode aperture window, rows or columns",
        unit="px",
        lo=1,
        hi=65536,
    ),
)

#: Every field by name.
FIELDS: dict[str, Field] = {f.name: f for f in (*SWEEP_FIELDS, *VIEW_FIELDS)}


def field(name: str) -> Field:
    """The field called ``name`` (KeyError naming the known ones otherwise).

    Parameters
    ----------
    name : str
        A field of :data:`FIELDS`.

    Returns
    -------
    Field
    """
    try:
        return FIELDS[name]
    except KeyError:
        raise KeyError(f"no parameter {name!r}; known: {', '.join(FIELDS)}") from None


def check(name: str, value: Any, **kw):
    """``field(name).check(value, **kw)``: the one check of a parameter's value.

    >>> check("cols", 300)
    Traceback (most recent call last):
    ...
    hol2lfd_qt.errors.ParameterError: cols: expected an integer, 1 <= x <= 256, got 300

    Parameters
    ----------
    name : str
        A field of :data:`FIELDS`.
    value : object
        The value.
    **kw
        ``where``, ``path``, ``error`` of :meth:`Field.check`.

    Returns
    -------
    object
        The normalised value.
    """
    return field(name).check(value, **kw)
