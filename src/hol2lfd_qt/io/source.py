"""One hologram source for every route: what to open, resolved once, read on demand.

:func:`open_source` takes what a person points at: a BCOM EXR pair (either file, or both),
one ``.mat`` (v5/v6/v7 or v7.3), ``.npy``/``.npz``, a b<>com 8-bit ``ampli``/``phase`` BMP
pair, a WUT display BMP (mono, or one of an ``_R/_G/_B`` set), or a folder holding one of
these (at most 3 files, dot-files ignored, as NRSH's loader). It reads headers only and
returns a :class:`HologramSource`: format, variable, family tag, size, kind, and the
sampling the file carries. :meth:`HologramSource.describe` is the dataset card (``hol2lfd
info``, the GUI's Input page); :meth:`HologramSource.load` reads the field into a
:class:`~hol2lfd_qt.hologram.Hologram` with the sampling of the config, checked against the
file's own values.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.hologram import BCOM_WAVELENGTHS_M, Hologram
from hol2lfd_qt.io import bmp_families as bmp
from hol2lfd_qt.io import families as fam
from hol2lfd_qt.io.exr import check_pair, read_pair
from hol2lfd_qt.io.mat import read_variable
from hol2lfd_qt.io.npyfile import NPY_VARIABLE, npy_arrays, read_npy
from hol2lfd_qt.io.readfile import hologram_suffix
from hol2lfd_qt.io.source_mat import open_mat

#: Formats a source can have.
FORMATS = ("exr-pair", "mat-v5", "mat-v7.3", "npy", "npz", "bmp-bcom8", "bmp-wut")
SUFFIXES = (".exr", ".mat", ".npy", ".npz", ".bmp")
#: Relative difference above which a file's pitch or wavelength disagrees with the config.
SAMPLING_RTOL = 1e-4
_EXR_PARTS = (("_real", "_imag"), ("_re", "_im"), ("_Real", "_Imag"), ("real", "imag"))


@dataclass(frozen=True)
class HologramSource:
    """A hologram file (or pair, or WUT colour set), resolved but not read.

    Parameters
    ----------
    paths : tuple of Path
        The file(s): one, a pair (EXR real/imag, BMP ampli/phase) or a WUT R/G/B set.
    format : str
        One of :data:`FORMATS`.
    variable : str
        The array read ('' for EXR and BMP files).
    family : str
        NRSH dataset tag (io.families.FAMILIES), '' when not known.
    shape : (int, int, int)
        (H, W, C) of the hologram.
    kind : str
        ``complex``, ``real``, ``binary`` (or ``numeric`` before a v5 read tells).
    name : str
        Default hologram name (file stem without ``_real``, ``ampli``, ``_R``).
    file_pitch, file_wavelengths : tuple of float or None
        Sampling the file carries (``CGH.setup.pp``, ``wlen``, ``pitch``, ``lambda``...).
    variables : tuple of str
        All arrays of the file (for ``--variable``).
    """

    paths: tuple[Path, ...]
    format: str
    variable: str = ""
    family: str = ""
    shape: tuple[int, int, int] = (0, 0, 0)
    kind: str = "complex"
    name: str = "hologram"
    file_pitch: tuple[float, ...] | None = None
    file_wavelengths: tuple[float, ...] | None = None
    variables: tuple[str, ...] = field(default=())

    def describe(self) -> dict:
        """The dataset card: family, format, variable, size, kind and the file's sampling
        (JSON-ready; absent values are None).

        Returns
        -------
        dict
        """
        h, w, c = self.shape
        return {
            "name": self.name,
            "family": self.family,
            "format": self.format,
            "variable": self.variable,
            "height": h,
            "width": w,
            "channels": c,
            "kind": self.kind,
            "pitch_m": list(self.file_pitch) if self.file_pitch else None,
            "wavelengths_m": list(self.file_wavelengths) if self.file_wavelengths else None,
            "variables": list(self.variables),
            "files": [str(p) for p in self.paths],
        }

    def sampling(self, config=None, *, pitch=None, wavelengths=None) -> tuple[tuple, tuple]:
        """(pitch, wavelengths) for this hologram: the config's (or the ones given), checked
        against the file's; the file's where nothing is given (as many wavelengths as
        channels); else the BCOM defaults
        (0.4 um; 640/532/473 nm for three channels, 532 nm for one).

        Parameters
        ----------
        config : NRSHConfig, optional
        pitch : float or (float, float), optional
            Overrides the config's (m).
        wavelengths : tuple of float, optional
            Overrides the config's (m).

        Returns
        -------
        ((float, float), tuple of float)

        Raises
        ------
        HologramFileError
            The file's pitch or wavelengths differ from the config's: one line naming both.
        """
        where = f"the config {config.path or config.name}" if config is not None else "given"
        if config is not None:
            pitch = config.pixel_pitch if pitch is None else pitch
            wavelengths = config.wlen if wavelengths is None else wavelengths
        cfg_paths = [config.path] if config is not None and config.path else []
        if pitch is not None and self.file_pitch:
            given = tuple(np.atleast_1d(pitch).astype(float))
            _agree(self, "pitch", self.file_pitch, given, where, cfg_paths)
        if wavelengths is not None and self.file_wavelengths:
            given = tuple(np.atleast_1d(wavelengths).astype(float))
            n = min(len(given), len(self.file_wavelengths))
            _agree(self, "wavelengths", self.file_wavelengths[:n], given[:n], where, cfg_paths)
        if pitch is None:
            pitch = self.file_pitch or (0.4e-6,)
        if wavelengths is None and self.file_wavelengths:  # one per channel the file has
            wavelengths = self.file_wavelengths[: max(self.shape[2], 1)]
        if wavelengths is None:
            wavelengths = _default_wavelengths(self.shape[2])
        p = tuple(float(x) for x in np.atleast_1d(pitch))
        return (p * 2 if len(p) == 1 else p[:2]), tuple(
            float(x) for x in np.atleast_1d(wavelengths)
        )

    def load(
        self, config=None, *, pitch=None, wavelengths=None, name=None, threads=None
    ) -> Hologram:
        """Read the hologram (see :meth:`sampling` for its pitch and wavelengths).

        A file with more channels than wavelengths keeps the first ones (the CTC's
        Piano16KR keeps the red channel of Piano16K); fewer is an error.

        Parameters
        ----------
        config : NRSHConfig, optional
            Sampling (see :meth:`sampling`).
        pitch, wavelengths : optional
            Overrides of the config's.
        name : str, optional
            Hologram name (default the source's).
        threads : int, optional
            v7.3 reader threads.

        Returns
        -------
        Hologram
            ``kind`` complex (complex64), real (float as stored) or binary (bool), with
            this source's family tag.

        Raises
        ------
        HologramFileError
            Unreadable or damaged files, sampling that disagrees, channels and wavelengths.
        """
        pitch, wavelengths = self.sampling(config, pitch=pitch, wavelengths=wavelengths)
        name = name or self.name
        if self.format == "exr-pair":
            holo = read_pair(*self.paths, pitch=pitch, wavelengths=wavelengths)
            return replace(holo, name=name, family=self.family)
        arr = self._read(threads)
        if arr.ndim == 2:
            arr = arr[:, :, None]
        if arr.ndim != 3 or min(arr.shape) < 1:
            raise HologramFileError(
                f"{self.paths[0]}: {self.variable or 'the array'} has shape {arr.shape}; "
                "expected (H, W) or (H, W, C)",
                *self.paths,
            )
        nch = len(wavelengths)
        if arr.shape[2] < nch:
            raise HologramFileError(
                f"{self.paths[0]}: {arr.shape[2]} channel(s) but {nch} wavelength(s)"
                + (f" in the config {config.name}" if config is not None else ""),
                *self.paths,
            )
        if arr.shape[2] > nch:
            arr = np.ascontiguousarray(arr[:, :, :nch])
        kind = {"b": "binary", "c": "complex"}.get(arr.dtype.kind, "real")
        return Hologram(
            field=arr,
            pitch=pitch,
            wavelengths=wavelengths,
            name=name,
            source=self.paths,
            kind=kind,
            family=self.family,
        )

    def _read(self, threads) -> np.ndarray:
        if self.format.startswith("mat"):
            return read_variable(self.paths[0], self.variable, threads=threads)
        if self.format in ("npy", "npz"):
            return read_npy(self.paths[0], self.variable if self.format == "npz" else None)

        if self.format == "bmp-bcom8":
            return bmp.read_bcom8(*self.paths)
        return bmp.read_wut(list(self.paths))


def _default_wavelengths(nch: int) -> tuple[float, ...]:
    if nch == 3:
        return BCOM_WAVELENGTHS_M
    return (BCOM_WAVELENGTHS_M[1],) * max(nch, 1)


def _agree(src: HologramSource, what: str, file_vals, given, where: str, cfg_paths) -> None:
    a = np.asarray(file_vals, dtype=float)
    b = np.asarray(given, dtype=float)
    if a.size == 1 or b.size == 1:
        a, b = a.ravel()[:1], b.ravel()[:1]
    elif a.size != b.size:
        a, b = a[: min(a.size, b.size)], b[: min(a.size, b.size)]
    if np.allclose(a, b, rtol=SAMPLING_RTOL, atol=0):
        return
    raise HologramFileError(
        f"{src.paths[0]}: the file's {what} {_fmt(file_vals)} differ from {where}'s {_fmt(given)}",
        src.paths[0],
        *cfg_paths,
    )


def _fmt(vals) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in vals) + "] m"


# -- opening ---------------------------------------------------------------------------


def open_source(
    path: str | Path,
    imag: str | Path | None = None,
    *,
    variable: str | None = None,
    family: str | None = None,
) -> HologramSource:
    """Resolve a hologram file (see the module docstring), reading headers only.

    Parameters
    ----------
    path : path
        A hologram file, the first of a pair, or a folder.
    imag : path, optional
        The second file of a pair (EXR imaginary part, BMP phase).
    variable : str, optional
        The array of a .mat/.npz file (``CGH.Hol``); default the families' names
        (io.families.VARIABLES), else the file's only 2-D/3-D array.
    family : str, optional
        The family tag; default from the loader rules.

    Returns
    -------
    HologramSource

    Raises
    ------
    HologramFileError
        Missing or unreadable files, unknown types, no hologram array.
    ParameterError
        An unknown family tag.
    """
    path = Path(path)
    if family is not None:
        fam.check_family(family)
    if imag is None and path.is_dir():
        path, imag = _from_folder(path)
    suffix = hologram_suffix(path, SUFFIXES)
    if suffix == ".exr":
        src = _open_exr(path, Path(imag) if imag is not None else None)
    elif suffix == ".bmp":
        src = _open_bmp(path, Path(imag) if imag is not None else None)
    elif suffix == ".mat":
        src = HologramSource(**open_mat(path, variable))
    else:
        src = _open_npy(path, variable)
    return replace(src, family=family) if family is not None else src


def _from_folder(folder: Path) -> tuple[Path, Path | None]:
    files = sorted(
        f for f in folder.iterdir()
        if f.is_file() and not f.name.startswith(".") and f.suffix.lower() in SUFFIXES
    )  # fmt: skip
    if not files or len(files) > 3:
        raise HologramFileError(
            f"{folder}: expected 1 to 3 hologram files (an EXR or BMP pair, a WUT R/G/B set,"
            f" one .mat/.npy/.npz), found {len(files)}",
            folder,
        )
    return files[0], (files[1] if len(files) == 2 else None)


def _exr_partner(path: Path) -> tuple[Path, Path]:
    stem = path.name[: -len(path.suffix)]
    for a, b in _EXR_PARTS:
        for x, y, real_first in ((a, b, True), (b, a, False)):
            i = stem.rfind(x)
            if i >= 0:
                other = path.with_name(stem[:i] + y + stem[i + len(x) :] + path.suffix)
                if other.is_file():
                    return (path, other) if real_first else (other, path)
    raise HologramFileError(
        f"{path}: no partner EXR (expected <name>_real.exr with <name>_imag.exr beside it)", path
    )


def _strip(stem: str, parts) -> str:
    for p in parts:
        i = stem.rfind(p)
        if i >= 0:
            return (stem[:i] + stem[i + len(p) :]).strip("_-. ") or stem
    return stem


def _open_exr(path: Path, imag: Path | None) -> HologramSource:
    if imag is None:
        real, imag = _exr_partner(path)
    elif "imag" in path.name.lower() and "imag" not in imag.name.lower():
        real, imag = imag, path
    else:
        real = path
    ri, _ = check_pair(real, imag)
    name = _strip(real.stem, ("_real", "_re", "_Real", "_REAL", "real"))
    return HologramSource(
        paths=(ri.path, Path(imag)),
        format="exr-pair",
        family="bcom32",
        shape=(ri.height, ri.width, len(ri.channels)),
        kind="complex",
        name=name,
    )


def _open_bmp(path: Path, other: Path | None) -> HologramSource:
    if other is None and ("ampli" in path.name.lower() or "phase" in path.name.lower()):
        other = bmp.bcom8_partner(path)
        if other is None:
            raise HologramFileError(
                f"{path}: no partner BMP (b<>com 8-bit holograms are *ampli*.bmp with "
                "*phase*.bmp beside it)",
                path,
            )
    if other is not None:
        if not bmp.is_bcom8_pair(path, Path(other)):
            raise HologramFileError(
                f"{path}, {other}: two BMPs must be an *ampli*/*phase* pair", path, other
            )
        pair = tuple(sorted((path, Path(other)), key=lambda p: "phase" in p.name.lower()))
        h, w, c = bmp.bmp_shape([pair[0]])
        if bmp.bmp_shape([pair[1]]) != (h, w, c):
            raise HologramFileError(
                f"{pair[0]} and {pair[1]} differ in size or colour planes", *pair
            )
        name = _strip(pair[0].stem, ("_ampli", "ampli", "_Ampli", "Ampli"))
        return HologramSource(
            paths=pair, format="bmp-bcom8", family="bcom8", shape=(h, w, c), name=name
        )
    files = bmp.wut_set(path)
    h, w, c = bmp.bmp_shape(files)
    name = _strip(files[0].stem, ("_R",)) if len(files) == 3 else path.stem
    return HologramSource(
        paths=tuple(files), format="bmp-wut", family="wut_disp", shape=(h, w, c), kind="real",
        name=name,
    )  # fmt: skip


def _open_npy(path: Path, variable: str | None) -> HologramSource:
    arrays = npy_arrays(path)
    fmt = "npy" if path.suffix.lower() == ".npy" else "npz"
    if fmt == "npy":
        variable = NPY_VARIABLE
    elif variable is None:
        cands = [k for k, (shape, _) in arrays.items() if len(shape) in (2, 3)]
        variable = fam.default_variable(list(arrays)) or (cands[0] if len(cands) == 1 else None)
        if variable is None:
            raise HologramFileError(
                f"{path}: {len(cands)} candidate arrays ({', '.join(arrays) or 'none'}); name "
                "one with --variable",
                path,
            )
    if variable not in arrays:
        raise HologramFileError(f"{path}: no array {variable!r} (has {', '.join(arrays)})", path)
    shape, kind = arrays[variable]
    if len(shape) not in (2, 3):
        raise HologramFileError(f"{path}: {variable} has shape {shape}; expected (H, W[, C])", path)
    return HologramSource(
        paths=(path,),
        format=fmt,
        variable=variable if fmt == "npz" else "",
        shape=(shape[0], shape[1], shape[2] if len(shape) == 3 else 1),
        kind=kind,
        name=path.stem,
        variables=tuple(arrays),
    )
