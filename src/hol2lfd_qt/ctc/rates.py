"""Rates of decoded holograms for ``ctc compare`` (docs/ctc.md, "Rates"): one total per
file (bits per complex pixel summed over the colours, the CTC's unit) or each colour's
own rate, as the CTC's per-colour curves use (``bitrateMap`` columns 2+2c).

* ``--rates 0.3 1.5 6`` — one total per file;
* ``--rates 0.1,0.1,0.1 0.5,0.5,0.5 …`` — per colour (R,G,B), the total is their sum;
* ``--rates-file rates.csv`` — a CSV with a ``file`` column (the file's name) and either a
  ``rate_bpp`` column or one column per colour named as the colours are (R, G, B; Y).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from hol2lfd_qt.ctc.compare import colour_names
from hol2lfd_qt.errors import HologramFileError, ParameterError
from hol2lfd_qt.io.nrsh_config import NRSHConfig

Rate = tuple[float | None, tuple[float, ...] | None]


def _positive(text: str, where: str, field: str) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise ParameterError(f"{where}: expected a number, got {text!r}", field=field) from None
    if not (v > 0 and math.isfinite(v)):
        raise ParameterError(f"{where}: expected a positive rate, got {text!r}", field=field)
    return v


def parse_rates(values: list[str], n_files: int, n_colours: int) -> list[Rate]:
    """(total, per colour or None) for each of ``n_files`` files from ``--rates``.

    Raises
    ------
    ParameterError
        A count that does not match, a value that is not a positive number (field
        ``--rates``).
    """
    if len(values) != n_files:
        raise ParameterError(
            f"{len(values)} rate(s) for {n_files} decoded file(s)", field="--rates"
        )
    out: list[Rate] = []
    for i, text in enumerate(values):
        parts = [t for t in str(text).split(",")]
        where = f"file {i + 1}"
        if len(parts) == 1:
            out.append((_positive(parts[0], where, "--rates"), None))
            continue
        if len(parts) != n_colours:
            raise ParameterError(
                f"{where}: {len(parts)} colour rate(s) in {text!r}, the hologram has "
                f"{n_colours} colour(s)",
                field="--rates",
            )
        per = tuple(_positive(t, where, "--rates") for t in parts)
        out.append((sum(per), per))
    return out


def read_rates_file(path: str | Path, config: NRSHConfig) -> dict[str, Rate]:
    """``{file name: (total, per colour or None)}`` from a rates CSV (module docstring).

    Raises
    ------
    HologramFileError
        Missing or unreadable file, no ``file`` column, neither ``rate_bpp`` nor every
        colour's column, a value that is not a positive number (file and line named), a
        file named twice.
    """

    p = Path(path)
    colours = colour_names(len(config.wlen))
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise HologramFileError(f"{p}: file not found", p) from None
    except (OSError, UnicodeDecodeError) as err:
        raise HologramFileError(f"{p}: not a readable text file ({err})", p) from None
    reader = csv.DictReader(text.splitlines())
    cols = [c.strip() for c in (reader.fieldnames or [])]
    if "file" not in cols:
        raise HologramFileError(f"{p}: line 1: expected a 'file' column, got {cols}", p)
    per_colour = all(c in cols for c in colours)
    if not per_colour and "rate_bpp" not in cols:
        raise HologramFileError(
            f"{p}: line 1: expected a 'rate_bpp' column or one per colour "
            f"({', '.join(colours)}), got {cols}",
            p,
        )
    out: dict[str, Rate] = {}
    for n, row in enumerate(reader, start=2):
        row = {(k or "").strip(): (v or "").strip() for k, v in row.items() if k is not None}
        name = Path(row.get("file", "")).name
        if not name:
            raise HologramFileError(f"{p}: line {n}: empty 'file'", p)
        if name in out:
            raise HologramFileError(f"{p}: line {n}: {name} is listed twice", p)
        try:
            if per_colour:
                per = tuple(_positive(row.get(c, ""), f"line {n}", c) for c in colours)
                out[name] = (sum(per), per)
            else:
                out[name] = (_positive(row.get("rate_bpp", ""), f"line {n}", "rate_bpp"), None)
        except ParameterError as err:
            raise HologramFileError(f"{p}: {err}", p) from None
    return out
