"""Resolve a .mat hologram (the fields of a :class:`~hol2lfd_qt.io.source.HologramSource`): the array
to read (the families' variable names, or the one given), its family tag and the sampling
the file carries (``CGH.setup.pp``/``wlen``, ``pp``/``wlen``, ``pitch``/``lambda``)."""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io import families as fam
from hol2lfd_qt.io import mat


def _plausible(vals, low: float, high: float):
    if vals and all(low < v < high for v in vals):
        return vals
    return None


def _file_numbers(path: Path, names, variables, low, high):
    for n in names:
        vals = mat.read_numbers(path, n, variables)
        if vals is not None:
            return _plausible(vals, low, high)
    return None


def open_mat(path: Path, variable: str | None) -> dict:
    """The source fields of a .mat file (headers and small variables read only).

    Parameters
    ----------
    path : Path
    variable : str or None
        The array to read; None: the families' names, else the only 2-D/3-D array.

    Returns
    -------
    dict
        Keyword arguments of :class:`~hol2lfd_qt.io.source.HologramSource`.

    Raises
    ------
    HologramFileError
        Unreadable file, no such variable, no hologram-like array, not 2-D/3-D.
    """
    version = mat.mat_version(path)
    variables = mat.list_variables(path)
    by_name = {v.name: v for v in variables}
    if variable is None:
        variable = fam.default_variable(list(by_name))
        if variable is None:
            big = [v.name for v in variables if len(v.shape) in (2, 3) and min(v.shape[:2]) > 1]
            if len(big) != 1:
                raise HologramFileError(
                    f"{path}: no hologram variable ({', '.join(fam.VARIABLES)}) and "
                    f"{len(big)} candidate arrays ({', '.join(big) or 'none'}); name one with "
                    "--variable",
                    path,
                )
            variable = big[0]
    if variable not in by_name:
        have = ", ".join(by_name) or "none"
        raise HologramFileError(f"{path}: no array variable {variable!r} (has {have})", path)
    var = by_name[variable]
    if len(var.shape) not in (2, 3) or min(var.shape[:2]) < 1:
        raise HologramFileError(
            f"{path}: {variable} has shape {var.shape}; expected (H, W) or (H, W, C)", path
        )
    kind = var.kind
    if kind == "numeric" and variable.split(".")[-1] == "dh":  # the family rule needs it
        kind = {"c": "complex", "b": "binary"}.get(
            mat.read_variable(path, variable).dtype.kind, "real"
        )
    shape = (var.shape[0], var.shape[1], var.shape[2] if len(var.shape) == 3 else 1)
    return dict(
        paths=(path,),
        format="mat-v7.3" if version == "7.3" else "mat-v5",
        variable=variable,
        family=fam.mat_family(variable, kind, set(by_name), path.name),
        shape=shape,
        kind=kind,
        name=path.stem,
        file_pitch=_file_numbers(path, fam.PITCH_VARIABLES, variables, 0, 1e-3),
        file_wavelengths=_file_numbers(path, fam.WAVELENGTH_VARIABLES, variables, 0, 1e-4),
        variables=tuple(by_name),
    )
