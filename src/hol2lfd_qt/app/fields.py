"""The parameter table as the routes use it: CLI flags, document checks, GUI ranges.

The table itself (:class:`Field`, :data:`SWEEP_FIELDS`, :data:`VIEW_FIELDS`) lives in
:mod:`hol2lfd_qt.optics.fields`, low enough for ``SweepParams`` and the kernels to check
with it; this module makes the routes' forms of it:

* :func:`add_flag` — an argparse flag from a field (type, metavar, help with the bounds);
* :func:`flag_values` — the sweep table a parsed command line gives (only flags given);
* :func:`check_table` — a preset's or job's ``[sweep]`` table checked key by key, naming
  the dotted field (``PresetError``);
* :func:`spin_range` — ``(lo, hi, step, decimals)`` for a GUI spin box (open bounds
  brought in by one shown step), so the GUI refuses what the checker refuses.

Adding a sweep parameter: a :class:`Field` in ``SWEEP_FIELDS`` and the same-named field on
``SweepParams``. The ``sweep`` command gets its flag (``add_flag`` over the table), presets
and job files its key and check (``check_table``), the GUI its spin box (``spin_range``).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterable
from pathlib import Path

from hol2lfd_qt.app.checks import check_keys, join
from hol2lfd_qt.errors import PresetError
from hol2lfd_qt.optics.fields import (
    ENGINE_CHOICES,
    ENGINES,
    FIELDS,
    FOCUS_METRICS,
    SWEEP_FIELDS,
    VIEW_FIELDS,
    VIEW_MODELS,
    Field,
    check,
    field,
)

__all__ = [
    "ENGINES",
    "ENGINE_CHOICES",
    "FIELDS",
    "FOCUS_METRICS",
    "SWEEP_FIELDS",
    "VIEW_FIELDS",
    "VIEW_MODELS",
    "Field",
    "add_flag",
    "check",
    "check_table",
    "field",
    "flag_help",
    "flag_values",
    "spin_range",
]


def flag_help(f: Field, extra: str = "") -> str:
    """The ``--help`` line of a field: its help, its bounds, and ``extra``.

    >>> flag_help(FIELDS["cols"])
    'quilt columns (1 <= x <= 256)'

    Parameters
    ----------
    f : Field
        The field.
    extra : str
        Appended after a semicolon.

    Returns
    -------
    str
    """
    text = f.help
    bounds = f.bounds()
    if bounds:
        text += f" ({bounds})"
    return text + (f"; {extra}" if extra else "")


def _argparse_type(f: Field, flag: str):
    """An argparse ``type=`` that checks one value with the field (one error text)."""

    def convert(text: str):
        try:
            value = int(text) if f.kind == "int" else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {f.expected()}, got {text!r}") from None
        return value

    convert.__name__ = f.name
    return convert


def add_flag(parser, name: str, *, help_extra: str = "", **overrides) -> argparse.Action:
    """Add the CLI flag of field ``name`` to ``parser`` (an argument group works too).

    The flag's default is ``None`` (not given: the preset's value, else the field's
    default), booleans are ``store_true``; bounds are checked later, by the field, so the
    error is the table's one line (``--flag: expected …, got …``).

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
    name : str
        The field.
    help_extra : str
        Appended to the help line.
    **overrides
        ``add_argument`` keywords that replace the table's (``type``, ``metavar``, ``help``).

    Returns
    -------
    argparse.Action
    """
    f = field(name)
    flag = overrides.pop("flag", f.flag)
    kw: dict = {"dest": f.name, "help": flag_help(f, help_extra)}
    if f.kind == "bool":
        kw["action"] = "store_true"
        kw["default"] = None
    elif f.kind == "choice":
        kw["choices"] = list(f.choices)
    else:
        kw["type"] = _argparse_type(f, flag)
        kw["metavar"] = f.metavar
        if f.kind == "pair":
            kw["nargs"] = 2
    kw.update(overrides)
    return parser.add_argument(flag, **kw)


def flag_values(args, fields: Iterable[Field]) -> dict:
    """``{name: value}`` of the fields whose flags were given (each checked by its field,
    the error naming the flag).

    Parameters
    ----------
    args : argparse.Namespace
    fields : iterable of Field

    Returns
    -------
    dict
        JSON-ready values (pairs as lists).
    """
    out = {}
    for f in fields:
        v = getattr(args, f.name, None)
        if v is None or (f.kind == "bool" and v is False):
            continue
        v = f.check(v, where=f.flag)
        out[f.name] = list(v) if f.kind == "pair" else v
    return out


def check_table(table: dict, *, path: str | Path | None, where: str) -> dict:
    """A ``[sweep]`` table checked key by key with the table's fields.

    Parameters
    ----------
    table : dict
        Keys of :data:`SWEEP_FIELDS`.
    path : path or None
        The document, for the messages.
    where : str
        The dotted name of the table (``sweep``, ``job[2].sweep``).

    Returns
    -------
    dict
        The normalised values.

    Raises
    ------
    PresetError
        An unknown key, or ``"<path>, field '<where>.<key>': expected …, got …"``.
    """
    by_name = {f.name: f for f in SWEEP_FIELDS}
    check_keys(table, set(by_name), path=path, field=where)
    return {
        k: by_name[k].check(v, where=join(where, k), path=path, error=PresetError)
        for k, v in table.items()
    }


def spin_range(name: str) -> tuple[float, float, float, int]:
    """``(lo, hi, step, decimals)`` of a GUI spin box for field ``name``: the smallest
    and largest values with ``decimals`` shown decimals that the field accepts (an open
    bound brought in by one shown decimal: ``hi_open`` 89 with 2 decimals → 88.99; a
    bound between two shown values rounded inwards), unbounded sides as ±1e9.

    >>> spin_range("aperture_deg")
    (0.0, 88.99, 0.5, 2)

    Parameters
    ----------
    name : str
        The field.

    Returns
    -------
    (float, float, float, int)
        lo, hi, step, decimals.
    """
    f = field(name)
    scale = 10.0**f.decimals if f.kind != "int" else 1.0
    lo, hi = -1e9, 1e9
    if f.lo is not None:  # the smallest shown value the field accepts
        lo = math.ceil(f.lo * scale) / scale
        lo += 1 / scale if f.lo_open and lo == f.lo else 0
    if f.hi is not None:  # the largest
        hi = math.floor(f.hi * scale) / scale
        hi -= 1 / scale if f.hi_open and hi == f.hi else 0
    return (round(lo, f.decimals), round(hi, f.decimals), f.step, f.decimals)
