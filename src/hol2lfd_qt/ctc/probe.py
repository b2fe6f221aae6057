"""Header checks of the CTC workflows' inputs and outputs, before any work is done
(docs/ctc.md, "Compare": "Checked first").

:func:`probe_field` reads only a hologram file's header (shape, element type, channels):
``.npy`` (memory-mapped header), ``.npz`` (each member's ``.npy`` header), the EXR pair
(both headers) and MATLAB v5/v7 (``whosmat``). A MATLAB v7.3 file's header is not read
here; it is checked when the file is loaded. :func:`check_output` refuses an output path
that cannot be written (a folder where a file is wanted, a file where a folder is
wanted, a parent that is a file), naming the flag.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from hol2lfd_qt.ctc.quantise import probe_quantised
from hol2lfd_qt.errors import HologramFileError, ParameterError
from hol2lfd_qt.io.exr import check_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.readfile import hologram_suffix

SUFFIXES = (".exr", ".npy", ".npz", ".mat")


def _exr_header(path: Path) -> tuple[tuple[int, ...], str]:
    stem = path.name[: -len(".exr")]
    for a, b in (("_real", "_imag"), ("_re", "_im"), ("_Real", "_Imag")):
        if stem.endswith(a):
            ri, _ii = check_pair(path, path.with_name(stem[: -len(a)] + b + ".exr"))
            return (ri.height, ri.width, len(ri.channels)), "complex (EXR pair)"
    raise HologramFileError(
        f"{path}: expected a name ending in _real.exr (its partner _imag.exr is read with it)",
        path,
    )


def _npy_header(path: Path) -> tuple[tuple[int, ...], str]:
    from numpy.lib import format as npf

    try:
        with open(path, "rb") as fh:
            version = npf.read_magic(fh)
            read = npf.read_array_header_1_0 if version == (1, 0) else npf.read_array_header_2_0
            shape, _fortran, dtype = read(fh)
            offset = fh.tell()
    except OSError as err:
        raise HologramFileError(f"{path}: not a readable .npy file ({err})", path) from None
    except (ValueError, SyntaxError, TypeError) as err:
        raise HologramFileError(
            f"{path}: not a .npy file, or its header is damaged ({err})", path
        ) from None
    if dtype.hasobject:
        raise HologramFileError(
            f"{path}: not a readable .npy file (holds Python objects, not numbers)", path
        )
    if dtype.kind != "c":
        raise HologramFileError(f"{path}: expected complex values, got {dtype}", path)
    need = offset + math.prod(shape) * dtype.itemsize
    if path.stat().st_size < need:
        raise HologramFileError(
            f"{path}: cut short ({path.stat().st_size} bytes, its header needs {need})", path
        )
    return tuple(shape), str(dtype)


def _npz_header(path: Path) -> tuple[tuple[int, ...], str]:
    try:
        shape, bits = probe_quantised(path)
    except (OSError, ValueError) as err:
        raise HologramFileError(
            f"{path}: not a quantised hologram written by 'hol2lfd ctc quantise' ({err})", path
        ) from None
    return shape, f"{bits}-bit quantised"


def _mat_header(path: Path, variable: str | None) -> tuple[tuple[int, ...], str] | None:
    import scipy.io

    try:
        found = scipy.io.whosmat(str(path))
    except NotImplementedError:
        return None  # v7.3 (HDF5): checked when loaded
    except (OSError, ValueError, TypeError) as err:
        raise HologramFileError(f"{path}: not a readable MATLAB file ({err})", path) from None
    if variable is not None:
        found = [f for f in found if f[0] == variable]
        if not found:
            return None  # the loader names the variables there are
    numeric = [f for f in found if len(f[1]) in (2, 3) and f[2] in ("double", "single")]
    if len(numeric) != 1:
        return None
    return tuple(numeric[0][1]), numeric[0][2]


def probe_field(
    path: str | Path, config: NRSHConfig, *, variable: str | None = None
) -> tuple[int, ...] | None:
    """The (H, W, C) of a hologram file from its header, checked against ``config``.

    Returns
    -------
    tuple of int or None
        ``None`` when the format's header is not read here (MATLAB v7.3).

    Raises
    ------
    HologramFileError
        Missing file, unsupported type, unreadable header, not complex, not 2-D/3-D,
        fewer channels than the cfg has wavelengths; the message names the file.
    """
    path = Path(path)
    suffix = hologram_suffix(path, SUFFIXES)
    if suffix == ".exr":
        got = _exr_header(path)
    elif suffix == ".npy":
        got = _npy_header(path)
    elif suffix == ".npz":
        got = _npz_header(path)
    else:
        got = _mat_header(path, variable)
    if got is None:
        return None
    shape, _kind = got
    if len(shape) == 2:
        shape = (*shape, 1)
    if len(shape) != 3 or min(shape[:2]) < 2:
        raise HologramFileError(f"{path}: expected (H, W) or (H, W, C), got {shape}", path)
    nch = len(config.wlen)
    if shape[2] < nch:
        raise HologramFileError(
            f"{path}: {shape[2]} channel(s) but the cfg {config.name} has {nch} wavelength(s)",
            path,
        )
    return (shape[0], shape[1], nch)


def check_inputs(
    original: Path, decoded: list[Path], config: NRSHConfig, *, variable: str | None = None
) -> None:
    """Every input's header (:func:`probe_field`), and every decoded one's size against
    the original's, before anything is rendered.

    Raises
    ------
    HologramFileError
        The first bad file, named.
    """
    want = probe_field(original, config, variable=variable)
    for p in decoded:
        got = probe_field(p, config, variable=variable)
        if want is not None and got is not None and got[:2] != want[:2]:
            raise HologramFileError(
                f"{p}: {got[0]}x{got[1]} differs from the original {original.name}'s "
                f"{want[0]}x{want[1]} (rows x cols)",
                p,
            )


def _first_existing(path: Path) -> Path:
    p = path.parent
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output(path: Path | None, flag: str, *, folder: bool = False) -> None:
    """Refuse an output path that cannot be written, before the work.

    Parameters
    ----------
    path : Path or None
        Nothing is checked for ``None``.
    flag : str
        The option, for the message (``--json``).
    folder : bool
        The path is a folder to create or fill (``--save-views``), not a file.

    Raises
    ------
    ParameterError
        ``<flag>: <path> ...`` saying what is in the way.
    """
    if path is None:
        return
    path = Path(path)
    if folder:
        if path.exists() and not path.is_dir():
            raise ParameterError(f"{path} is a file, expected a folder", field=flag)
    elif path.is_dir():
        raise ParameterError(f"{path} is a folder, expected a file name", field=flag)
    base = _first_existing(path) if not path.exists() else path.parent
    if not base.is_dir():
        raise ParameterError(f"{base} is a file, so {path} cannot be written", field=flag)
    if not os.access(base, os.W_OK | os.X_OK):
        raise ParameterError(f"{base} is not writable", field=flag)
    if path.exists() and not os.access(path, os.W_OK) and not folder:
        raise ParameterError(f"{path} is not writable", field=flag)


def check_outputs(outputs: dict[str, tuple[Path | None, bool]]) -> None:
    """:func:`check_output` for every ``flag: (path, folder)``; also refuses two flags
    naming one file."""
    seen: dict[Path, str] = {}
    for flag, (path, folder) in outputs.items():
        check_output(path, flag, folder=folder)
        if path is not None:
            key = Path(os.path.abspath(path))
            if key in seen:
                raise ParameterError(f"{path} is also given to {seen[key]}", field=flag)
            seen[key] = flag
