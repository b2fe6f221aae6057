"""Hologram sources as the routes ask for them: one file (or pair) to open, its dataset
card, its hologram with the config's sampling (:mod:`hol2lfd_qt.io.source`), and the
family holograms of ``hol2lfd synth --family`` (:mod:`hol2lfd_qt.synth.families`).

``hol2lfd info``, the ``--hologram/--variable/--family`` options, presets with a
``dataset.file``, the CTC commands and the GUI's Input page come here.
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.families import FAMILIES, VARIABLES, check_family
from hol2lfd_qt.io.source import FORMATS, HologramSource, open_source
from hol2lfd_qt.synth.families import SYNTH_FAMILIES, write_family

__all__ = [
    "FAMILIES",
    "FORMATS",
    "SYNTH_FAMILIES",
    "VARIABLES",
    "HologramSource",
    "check_family",
    "describe_lines",
    "load_source",
    "open_source",
    "write_family",
]


def load_source(
    path: str | Path,
    imag: str | Path | None = None,
    *,
    variable: str | None = None,
    family: str | None = None,
    config=None,
    name: str | None = None,
) -> Hologram:
    """Open and read a hologram file (or pair) with ``config``'s sampling (checked against
    the file's own); see :func:`hol2lfd_qt.io.source.open_source`.

    Returns
    -------
    Hologram
        Its ``kind`` (complex, real, binary) and ``family`` as the file has them.
    """
    src = open_source(path, imag, variable=variable, family=family)
    return src.load(config, name=name)


def describe_lines(card: dict) -> list[str]:
    """The dataset card (:meth:`HologramSource.describe`) as text lines for ``info``."""
    out = [
        f"  family       {card['family'] or '(not known; give --family)'}",
        f"  format       {card['format']}"
        + (f", variable {card['variable']}" if card["variable"] else ""),
        f"  samples      {card['kind']}",
    ]
    if card["pitch_m"] or card["wavelengths_m"]:
        pp = ", ".join(f"{p * 1e6:g}" for p in card["pitch_m"] or []) or "-"
        wl = ", ".join(f"{w * 1e9:g}" for w in card["wavelengths_m"] or []) or "-"
        out.append(f"  in the file  pitch {pp} um, wavelengths {wl} nm")
    others = [v for v in card["variables"] if v != card["variable"]]
    if others:
        out.append(f"  variables    {', '.join(others)} (also in the file; --variable)")
    return out
