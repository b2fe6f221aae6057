"""TOML presets: a named, versioned :class:`~hol2lfd_qt.app.recipe.Recipe` with its dataset.

A preset names the dataset (where to obtain it, expected files and sizes), the NRSH config
it uses, the sweep parameters, the quilt target and the output naming; it is read by the
same parser as a batch job entry (:func:`~hol2lfd_qt.app.parse.recipe_from_dict`), plus
three keys of its own: ``format``, ``description`` and ``version``. Example
(``presets/dices4k.toml``; the schema is in docs/batch.md)::

    format = 1
    name = "dices4k"
    description = "..."

    [dataset]
    name = "dices4k"
    url = "https://plenodb.jpeg.org/holo/bcom"
    real = "dices4k_real.exr"
    imag = "dices4k_imag.exr"
    width = 4096
    height = 4096

    [config]
    file = "../configs/bcom/dices4k_000.txt"   # relative to the preset file

    [sweep]
    distance_m = 0.0017
    h_range_deg = [-20.0, 20.0]

The dataset's files are looked for in the ``data_dir`` given, else ``$HOL2LFD_DATA_DIR``,
else beside the preset. Unknown keys and wrong types are errors naming the file and the
dotted field.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, fields
from pathlib import Path

from hol2lfd_qt.app.parse import PRESET_FORMAT, Preset, file_exists, load_preset, preset_from_dict
from hol2lfd_qt.app.sources import check_file_dataset
from hol2lfd_qt.app.specs import UNKNOWN, DatasetSpec, OutputSpec, QuiltSpec
from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.exr import check_pair
from hol2lfd_qt.io.readfile import require_regular
from hol2lfd_qt.paths import presets_dir
from hol2lfd_qt.progress import Progress

__all__ = [
    "PRESET_FORMAT",
    "UNKNOWN",
    "DatasetSpec",
    "FileCheck",
    "OutputSpec",
    "Preset",
    "QuiltSpec",
    "check_dataset",
    "list_presets",
    "load_preset",
    "preset_from_dict",
    "preset_to_dict",
    "save_preset",
    "sha256_file",
]


def list_presets(folder: str | Path | None = None) -> list[Path]:
    """The ``*.toml`` files of ``folder`` (default: the shipped presets), sorted.

    Parameters
    ----------
    folder : path, optional
        A presets folder.

    Returns
    -------
    list of Path
    """

    folder = Path(folder) if folder is not None else presets_dir()
    return sorted(folder.glob("*.toml"))


def _config_table(preset: Preset) -> dict:
    if preset.config_file:
        return {"file": preset.config_file, **preset.config_overrides}
    c = preset.config
    return {
        "wlen": list(c.wlen),
        "pixel_pitch": list(c.pixel_pitch),
        "method": c.method,
        "zero_pad": c.zero_pad,
        "apod": c.apod,
        "perc_clip": c.perc_clip,
        "perc_value": c.perc_value,
        "hist_stretch": c.hist_stretch,
        "save_intensity": c.save_intensity,
        "bit_depth": c.bit_depth,
    }


def preset_to_dict(preset: Preset) -> dict:
    """The TOML-ready dict of ``preset`` (the config as a file reference when it had one).

    Parameters
    ----------
    preset : Preset

    Returns
    -------
    dict
        Tables ``dataset``, ``config``, ``sweep``, ``quilt``, ``output`` and the top keys;
        empty and None values are left out.
    """
    ds = {f.name: getattr(preset.dataset, f.name) for f in fields(DatasetSpec)}
    ds = {
        k: list(v) if isinstance(v, tuple) else v for k, v in ds.items() if v not in ("", None, ())
    }
    quilt = {f.name: getattr(preset.quilt, f.name) for f in fields(QuiltSpec)}
    return {
        "format": PRESET_FORMAT,
        "name": preset.name,
        "version": preset.version,
        "description": preset.description,
        "colour": preset.colour,
        "dataset": ds,
        "config": _config_table(preset),
        "sweep": preset.sweep.to_dict(),
        "quilt": {k: v for k, v in quilt.items() if v is not None},
        "output": {f.name: getattr(preset.output, f.name) for f in fields(OutputSpec)},
        **({"device": preset.device} if preset.device is not None else {}),
    }


def save_preset(preset: Preset, path: str | Path) -> Path:
    """Write ``preset`` as TOML (atomically).

    Parameters
    ----------
    preset : Preset
    path : path
        The ``.toml`` file to write.

    Returns
    -------
    Path
        ``path``.
    """
    import tomli_w

    return write_text(path, tomli_w.dumps(preset_to_dict(preset)))


def sha256_file(path: str | Path, *, chunk: int = 1 << 22) -> str:
    """SHA-256 of a file, read in ``chunk``-byte pieces.

    Parameters
    ----------
    path : path
    chunk : int
        Bytes read at a time.

    Returns
    -------
    str
        64 lowercase hex digits.
    """
    h = hashlib.sha256()
    with open(require_regular(path), "rb") as f:
        while b := f.read(chunk):
            h.update(b)
    return h.hexdigest()


# -- dataset check (``hol2lfd presets check``) -------------------------------------------


@dataclass(frozen=True)
class FileCheck:
    """One verified expectation of a preset's dataset.

    Parameters
    ----------
    item : str
        What was checked, e.g. ``"real.exists"``, ``"pair.width"``, ``"imag.sha256"``.
    ok : bool or None
        True (matches), False (differs or missing) or None (nothing to compare with: the
        preset marks the value unknown).
    message : str
        What was found, and what was expected.
    path : Path or None
        The file concerned.
    """

    item: str
    ok: bool | None
    message: str
    path: Path | None = None


def _compare(item: str, want, got, what: str, p: Path) -> FileCheck:
    if want == UNKNOWN:
        return FileCheck(item, None, f"{got}{what} (expected value unknown)", p)
    return FileCheck(item, got == want, f"{got}{what}, expected {want}", p)


def _pair_checks(ds: DatasetSpec, real: Path, imag: Path) -> list[FileCheck]:
    try:
        ri, _ = check_pair(real, imag)
    except HologramFileError as err:
        return [FileCheck("pair.exr", False, str(err), real)]
    out = [
        FileCheck(
            "pair.exr",
            True,
            f"EXR pair, {ri.width}x{ri.height}, channels {','.join(ri.channels)}",
            real,
        )
    ]
    for item, want, got in (
        ("pair.width", ds.width, ri.width),
        ("pair.height", ds.height, ri.height),
        ("pair.channels", ds.channels, len(ri.channels)),
    ):
        out.append(_compare(item, want, got, "", real))
    return out


def check_dataset(preset: Preset, data_dir: str | Path | None = None, *, checksums: bool = True):
    """Verify that the files ``preset`` expects are in ``data_dir`` and match.

    A generator (hashing multi-GB EXR files takes a while): drive it with
    :func:`hol2lfd_qt.progress.drive`.

    Parameters
    ----------
    preset : Preset
    data_dir : path, optional
        Folder of the dataset's files (see :meth:`Recipe.hologram_files`).
    checksums : bool
        Also compare SHA-256 checksums.

    Yields
    ------
    Progress
        Stage ``"check"``.

    Returns
    -------
    list of FileCheck
        Existence, EXR pair, width, height, channels, byte sizes and checksums.
    """

    ds = preset.dataset
    files = preset.hologram_files(data_dir)
    if len(files) == 1:  # one hologram file (.mat, .npy/.npz, BMP): app.sources
        found = yield from check_file_dataset(ds, files[0], checksums=checksums)
        return [FileCheck(*c) for c in found]
    real, imag = files
    out: list[FileCheck] = []
    total = 3 + 2 * int(checksums)
    yield Progress("check", 0, total, f"looking for {real.name}, {imag.name}")
    for part, p in (("real", real), ("imag", imag)):
        found = file_exists(p)
        out.append(
            FileCheck(f"{part}.exists", found, f"{p} {'found' if found else 'not found'}", p)
        )
    yield Progress("check", 1, total, "reading EXR headers")
    if not all(c.ok for c in out):
        return out
    out += _pair_checks(ds, real, imag)
    if out[-1].item == "pair.exr":  # not an EXR pair: nothing more to compare
        return out
    yield Progress("check", 2, total, "file sizes")
    for part, p, want in (("real", real, ds.bytes_real), ("imag", imag, ds.bytes_imag)):
        out.append(_compare(f"{part}.bytes", want, p.stat().st_size, " bytes", p))
    done = 3
    yield Progress("check", done, total, "checksums")
    if checksums:
        for part, p, want in (("real", real, ds.sha256_real), ("imag", imag, ds.sha256_imag)):
            want = want.lower() if want != UNKNOWN else want
            out.append(_compare(f"{part}.sha256", want, sha256_file(p), "", p))
            done += 1
            yield Progress("check", done, total, f"sha256 {p.name}")
    return out
