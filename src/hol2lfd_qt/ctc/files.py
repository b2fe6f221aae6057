"""Hologram files for the CTC workflows: original and decoded fields in several formats.

* ``<name>_real.exr`` (with its ``<name>_imag.exr`` partner) — the BCOM convention;
* ``.npy`` — a complex array (H, W) or (H, W, C);
* ``.npz`` — a quantised hologram written by ``hol2lfd ctc quantise`` (dequantised on
  reading);
* ``.mat`` — a MATLAB v5/v6/v7 or v7.3 (HDF5) file (``variable`` picks the array; by
  default the JPEG Pleno families' names ``Hbin``, ``data``, ``Hol``, ``CGH.Hol``, ``H``,
  ``cghF``, ``dh``, ``u1``, else the file's only 2-D/3-D array).

Sampling (pitch, wavelengths) comes from the CTC cfg values, as in NRSH.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hol2lfd_qt.ctc.quantise import load_quantised
from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import read_pair
from hol2lfd_qt.io.mat import read_variable
from hol2lfd_qt.io.npyfile import read_npy
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.readfile import hologram_suffix, require_regular
from hol2lfd_qt.io.source_mat import open_mat

SUFFIXES = (".exr", ".npy", ".npz", ".mat")
_RATE_RE = re.compile(r"(\d+(?:(?:dot|\.)\d+)?)bpp", re.IGNORECASE)


def rate_from_name(name: str) -> float | None:
    """The rate in a CTC-style file name (``..._0dot75bpp_...`` or ``..._0.75bpp``).

    Parameters
    ----------
    name : str
        A file name or path.

    Returns
    -------
    float or None
        The rate in bits per pixel; ``None`` when the name carries none.
    """
    m = _RATE_RE.search(Path(name).name)
    return float(m.group(1).lower().replace("dot", ".")) if m else None


def series_from_name(name: str) -> str | None:
    """The series a rate-point file belongs to: its name without the rate, the ``_real``
    part and the extension (``demo_hybrid_12bpp.npz`` → ``demo_hybrid``).

    Parameters
    ----------
    name : str
        A file name or path.

    Returns
    -------
    str or None
        ``None`` when the name carries no rate (or nothing beside it).
    """
    stem = Path(name).name
    for suffix in SUFFIXES:
        if stem.lower().endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    if not _RATE_RE.search(stem):
        return None
    rest = _RATE_RE.sub("", stem)
    rest = rest[:-5] if rest.endswith("_real") else rest
    while "__" in rest:
        rest = rest.replace("__", "_")
    return rest.strip("_-. ") or None


def default_codecs(paths: list[Path], default: str = "decoded") -> list[str]:
    """A codec name per file: its series (:func:`series_from_name`), so that a folder with
    two codecs at the same rates gives two curves; ``default`` for names without a rate,
    and for all files when every series would hold one file only (a name part that
    changes with the rate, such as a QP).

    Parameters
    ----------
    paths : list of Path
    default : str

    Returns
    -------
    list of str
        One name per path.
    """
    series = [series_from_name(p.name) for p in paths]
    named = [s for s in series if s is not None]
    if len(paths) > 1 and len(set(named)) == len(named):
        return [default] * len(paths)
    return [s or default for s in series]


def _imag_partner(real: Path) -> Path:
    stem = real.name[: -len(".exr")]
    for a, b in (("_real", "_imag"), ("_re", "_im"), ("_Real", "_Imag")):
        if stem.endswith(a):
            return real.with_name(stem[: -len(a)] + b + ".exr")
    raise HologramFileError(
        f"{real}: expected a name ending in _real.exr (its partner _imag.exr is read with it)",
        real,
    )


def _from_mat(path: Path, variable: str | None) -> np.ndarray:
    """The hologram array of a MATLAB v5/v6/v7 or v7.3 (HDF5) file: ``variable``, else the
    JPEG Pleno families' names (io.families.VARIABLES), else its only 2-D/3-D array."""

    require_regular(path, what="MATLAB file")
    return read_variable(path, open_mat(path, variable)["variable"])


def _read_array(path: Path, variable: str | None) -> np.ndarray:
    suffix = path.suffix.lower()
    if suffix == ".npy":
        return read_npy(path)
    if suffix == ".npz":
        try:
            return load_quantised(path).dequantise()
        except (OSError, KeyError, ValueError) as err:
            raise HologramFileError(
                f"{path}: not a quantised hologram written by 'hol2lfd ctc quantise' ({err})",
                path,
            ) from None
    return _from_mat(path, variable)


def load_field(
    path: str | Path,
    config: NRSHConfig,
    *,
    variable: str | None = None,
    name: str | None = None,
) -> Hologram:
    """Read a hologram file (see the module docstring) with the sampling of ``config``.

    A file with more channels than ``config`` has wavelengths keeps the first ones (the
    CTC's Piano16KR keeps the red channel of Piano16K).

    Raises
    ------
    HologramFileError
        Missing or unreadable file, wrong suffix, not complex-valued, too few channels,
        non-finite values; the message names the file.
    """
    path = Path(path)
    suffix = hologram_suffix(path, SUFFIXES)
    nch = len(config.wlen)
    if suffix == ".exr":
        imag = _imag_partner(path)
        holo = read_pair(path, imag, pitch=config.pixel_pitch, name=name)
        field = holo.field
        source: tuple[Path, ...] = holo.source
        default_name = holo.name
    else:
        field = _read_array(path, variable)
        source = (path,)
        default_name = path.stem
        if field.ndim == 2:
            field = field[:, :, None]
        if field.ndim != 3 or min(field.shape[:2]) < 2:
            raise HologramFileError(
                f"{path}: expected (H, W) or (H, W, C), got {field.shape}", path
            )
        if not np.iscomplexobj(field):
            raise HologramFileError(f"{path}: expected complex values, got {field.dtype}", path)
    if field.shape[2] < nch:
        raise HologramFileError(
            f"{path}: {field.shape[2]} channel(s) but the cfg {config.name} has {nch} "
            "wavelength(s)",
            path,
        )
    field = np.ascontiguousarray(field[:, :, :nch], dtype=np.complex64)
    if not np.isfinite(field).all():
        raise HologramFileError(f"{path}: non-finite values (NaN or Inf)", path)
    return Hologram(
        field=field,
        pitch=config.pixel_pitch,
        wavelengths=config.wlen,
        name=name or default_name,
        source=source,
    )


def expand_paths(paths: list[Path]) -> list[Path]:
    """Files as given; a folder contributes its hologram files (EXR: the _real ones),
    sorted by the rate in their names, then by name.

    Raises
    ------
    HologramFileError
        A folder without hologram files.
    """
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = [
                f for f in p.iterdir()
                if f.suffix.lower() in SUFFIXES and (f.suffix.lower() != ".exr" or "_real" in f.stem)
            ]  # fmt: skip
            if not found:
                raise HologramFileError(f"{p}: no hologram files (.exr pairs, .npy, .npz, .mat)", p)
            found.sort(key=lambda f: (rate_from_name(f.name) or 0.0, f.name))
            out += found
        else:
            out.append(p)
    return out
