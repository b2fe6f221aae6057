"""The small parts of a recipe: dataset, quilt target and outputs, each parsed from its table.

See docs/batch.md for the tables as they appear in presets and job files.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from hol2lfd_qt.app.checks import (
    MAX_NAME_CHARS,
    check_keys,
    expect_bool,
    expect_int,
    expect_name,
    expect_number,
    expect_str,
    expect_table,
    join,
)
from hol2lfd_qt.app.sources import check_source_text
from hol2lfd_qt.errors import PresetError
from hol2lfd_qt.io.png import PNG_COMPRESSION

UNKNOWN = "unknown"
COLOURS = ("rgb", "R", "G", "B")
FITS = ("letterbox", "crop")
FORMATS = ("png", "jpg")
#: The tile of the Looking Glass Portrait (pixels): a quilt without an explicit size gets
#: tiles of this size (8 x 6 views: the Portrait's 3360 x 3360 quilt).
PORTRAIT_TILE = (420, 560)


@dataclass(frozen=True)
class DatasetSpec:
    """Where a hologram comes from and what its files look like.

    Parameters
    ----------
    name : str
        Dataset name (also the hologram's name and the default quilt name).
    url, licence, parameters_source, notes : str
        Where to obtain it, its licence, where the parameters come from, free notes.
    real, imag : str
        Expected file names of the EXR pair.
    file : str
        Instead of a pair: the one hologram file (``.mat`` v5-v7.3, ``.npy``/``.npz``, a
        BMP of a b<>com or WUT set; io.source.open_source).
    variable, family : str
        The array of a ``.mat``/``.npz`` file (default: the families' names) and the NRSH
        dataset tag (default: the loader rules); io.families.
    bytes_file, sha256_file : int or str
        Expected size and SHA-256 of ``file`` (or ``"unknown"``).
    width, height, channels : int or "unknown"
        Expected size (samples) and colour channels.
    sha256_real, sha256_imag : str
        Expected SHA-256 checksums (64 hex digits) or ``"unknown"``.
    bytes_real, bytes_imag : int or "unknown"
        Expected file sizes in bytes.
    synthetic : str
        A generator scene (``"demo"``) instead of files; ``size`` (samples per side) and
        ``seed`` parametrise it.
    test_distances_m : tuple of float or "unknown"
        JPEG Pleno test-condition distances (m).
    unknown : tuple of str
        Dotted fields whose value could not be established (values are never invented).
    """

    name: str
    url: str = UNKNOWN
    real: str = ""
    imag: str = ""
    width: int | str = UNKNOWN
    height: int | str = UNKNOWN
    channels: int | str = 3
    sha256_real: str = UNKNOWN
    sha256_imag: str = UNKNOWN
    bytes_real: int | str = UNKNOWN
    bytes_imag: int | str = UNKNOWN
    licence: str = UNKNOWN
    parameters_source: str = UNKNOWN
    synthetic: str = ""
    size: int = 2048
    seed: int = 0
    notes: str = ""
    test_distances_m: tuple[float, ...] | str = UNKNOWN
    unknown: tuple[str, ...] = ()
    file: str = ""
    variable: str = ""
    family: str = ""
    bytes_file: int | str = UNKNOWN
    sha256_file: str = UNKNOWN


@dataclass(frozen=True)
class QuiltSpec:
    """Quilt target.

    Parameters
    ----------
    width, height : int or None
        Total quilt size in pixels (multiples of the sweep's cols and rows), or None for
        tiles of the Portrait's 420 x 560 pixels (see :meth:`Recipe.layout`).
    fit : str
        ``letterbox`` (keep the view's aspect with black bars) or ``crop``.
    format : str
        ``png`` or ``jpg``.
    """

    width: int | None = None
    height: int | None = None
    fit: str = "letterbox"
    format: str = "png"


@dataclass(frozen=True)
class OutputSpec:
    """What a run writes.

    Parameters
    ----------
    name : str
        Quilt base name; empty: the hologram's name.
    views : bool
        Also write the single views (NRSH names) and views.json.
    npy : bool
        Also write each view's float image as ``.npy``.
    png_compression : str
        How the view PNGs are deflated: ``auto`` (where it pays: a speckled 16-bit view
        barely shrinks, so it is stored), ``fast``, ``none`` (stored, the quickest, the
        largest files) or ``small`` (:data:`hol2lfd_qt.io.png.PNG_COMPRESSION`). All
        are standard PNGs.
    """

    name: str = ""
    views: bool = True
    npy: bool = False
    png_compression: str = "auto"


def _names(cls) -> set[str]:
    return {f.name for f in fields(cls)}


_INT_OR_UNKNOWN = ("width", "height", "channels", "bytes_real", "bytes_imag", "bytes_file")
_TEXT = ("url", "licence", "parameters_source", "notes")


def _dataset_value(key: str, v, *, path, where: str):
    f = join(where, key)
    if key == "name":
        return expect_name(v, path=path, field=f)
    if key in ("real", "imag", "file"):
        return expect_name(v, path=path, field=f) if v != "" else v
    if key in ("variable", "family"):
        return check_source_text(key, v, path=path, field=f)
    if key in _INT_OR_UNKNOWN:
        if v == UNKNOWN:
            return v
        if isinstance(v, str) or isinstance(v, bool) or not isinstance(v, int):
            raise PresetError(
                f'expected an integer or "unknown", got {v!r:.60}', path=path, field=f
            )
        return expect_int(v, path=path, field=f, lo=0, hi=2**62)
    if key in ("sha256_real", "sha256_imag", "sha256_file"):
        s = expect_str(v, path=path, field=f, max_chars=64)
        if s != UNKNOWN and not (len(s) == 64 and all(c in "0123456789abcdefABCDEF" for c in s)):
            raise PresetError(f'expected 64 hex digits or "unknown", got {s!r}', path=path, field=f)
        return s
    if key in _TEXT:
        return expect_str(v, path=path, field=f)
    if key == "synthetic":
        s = expect_str(v, path=path, field=f, max_chars=MAX_NAME_CHARS)
        if s not in ("", "demo"):
            raise PresetError(
                f"unknown synthetic scene {s!r} (expected 'demo')", path=path, field=f
            )
        return s
    if key == "size":
        return expect_int(v, path=path, field=f, lo=16, hi=16384)
    if key == "seed":
        return expect_int(v, path=path, field=f, lo=0, hi=2**32 - 1)
    if key == "test_distances_m":
        if v == UNKNOWN:
            return v
        if not isinstance(v, list) or not v or len(v) > 64:
            raise PresetError(
                f'expected a non-empty list of distances >= 0 m or "unknown", got {v!r:.60}',
                path=path,
                field=f,
            )
        return tuple(expect_number(x, path=path, field=f, lo=0.0) for x in v)
    # key == "unknown"
    if not isinstance(v, list) or len(v) > 256:
        raise PresetError(
            f"expected a list of dotted field names, got {v!r:.60}", path=path, field=f
        )
    out = tuple(expect_str(x, path=path, field=f, max_chars=MAX_NAME_CHARS) for x in v)
    if not all(out):
        raise PresetError("expected non-empty field names", path=path, field=f)
    return out


def dataset_from_table(table, *, path, where: str = "dataset") -> DatasetSpec:
    """Validate a ``[dataset]`` table into a :class:`DatasetSpec`.

    Parameters
    ----------
    table : dict
        The ``[dataset]`` table (keys of :class:`DatasetSpec`).
    path : Path or None
        The document, for the messages.
    where : str
        Dotted name of the table, for the messages.

    Returns
    -------
    DatasetSpec

    Raises
    ------
    PresetError
        Unknown key, wrong type, missing name, a file dataset without both file names, an
        unknown synthetic scene; the field is named.
    """
    table = expect_table(table, path=path, field=where)
    check_keys(table, _names(DatasetSpec), path=path, field=where)
    values = {k: _dataset_value(k, v, path=path, where=where) for k, v in table.items()}
    if "name" not in values:
        raise PresetError("missing", path=path, field=join(where, "name"))
    ds = DatasetSpec(**values)
    if ds.file and (ds.real or ds.imag):
        raise PresetError(
            "give either 'file' or 'real' and 'imag', not both",
            path=path,
            field=join(where, "file"),
        )
    if not ds.synthetic and not ds.file and not (ds.real and ds.imag):
        raise PresetError(
            "a file dataset needs 'real' and 'imag' file names",
            path=path,
            field=join(where, "real"),
        )
    return ds


def quilt_from_table(table, base: QuiltSpec, *, path, where: str = "quilt") -> QuiltSpec:
    """``base`` with the values of a ``[quilt]`` table (validated; sizes 16..16384 px).

    Parameters
    ----------
    table : dict
        The ``[quilt]`` table: ``width``, ``height``, ``fit``, ``format``.
    base : QuiltSpec
        The values the table overrides.
    path : Path or None
        The document, for the messages.
    where : str
        Dotted name of the table, for the messages.

    Returns
    -------
    QuiltSpec

    Raises
    ------
    PresetError
        Unknown key, a size that is not an integer in 16..16384, an unknown fit or format.
    """
    table = expect_table(table, path=path, field=where)
    check_keys(table, _names(QuiltSpec), path=path, field=where)
    values = {}
    for k in ("width", "height"):
        if k in table:
            values[k] = expect_int(table[k], path=path, field=join(where, k), lo=16, hi=16384)
    for k, allowed in (("fit", FITS), ("format", FORMATS)):
        if k in table:
            v = table[k]
            if v not in allowed:
                raise PresetError(
                    f"expected {' or '.join(repr(a) for a in allowed)}, got {v!r:.60}",
                    path=path,
                    field=join(where, k),
                )
            values[k] = v
    return replace(base, **values)


def output_from_table(table, base: OutputSpec, *, path, where: str = "output") -> OutputSpec:
    """``base`` with the values of an ``[output]`` table (validated).

    Parameters
    ----------
    table : dict
        The ``[output]`` table: ``name``, ``views``, ``npy``, ``png_compression``.
    base : OutputSpec
        The values the table overrides.
    path : Path or None
        The document, for the messages.
    where : str
        Dotted name of the table, for the messages.

    Returns
    -------
    OutputSpec

    Raises
    ------
    PresetError
        Unknown key, a name that is not a plain name, a flag that is not a bool.
    """
    table = expect_table(table, path=path, field=where)
    check_keys(table, _names(OutputSpec), path=path, field=where)
    values = {}
    if "name" in table:
        v = table["name"]
        values["name"] = expect_name(v, path=path, field=join(where, "name")) if v else ""
    for k in ("views", "npy"):
        if k in table:
            values[k] = expect_bool(table[k], path=path, field=join(where, k))
    if "png_compression" in table:
        f = join(where, "png_compression")
        v = expect_str(table["png_compression"], path=path, field=f, max_chars=16)
        if v not in PNG_COMPRESSION:
            raise PresetError(
                f"expected one of {', '.join(PNG_COMPRESSION)}, got {v!r}", path=path, field=f
            )
        values["png_compression"] = v
    return replace(base, **values)


def check_quilt_fits(quilt: QuiltSpec, cols: int, rows: int, *, path, where: str = "quilt"):
    """Refuse an explicit quilt size that is not a multiple of the sweep's cols/rows.

    Parameters
    ----------
    quilt : QuiltSpec
        The quilt target.
    cols, rows : int
        Views across and down (the sweep's).
    path : Path or None
        The document, for the messages.
    where : str
        Dotted name of the quilt table, for the messages.

    Raises
    ------
    PresetError
        Width or height not a multiple of cols or rows, or only one of them given.
    """
    for k, n, what in (("width", cols, "cols"), ("height", rows, "rows")):
        v = getattr(quilt, k)
        if v is not None and v % n:
            raise PresetError(
                f"{v} px is not a multiple of sweep.{what} = {n}", path=path, field=join(where, k)
            )
    if (quilt.width is None) != (quilt.height is None):
        raise PresetError(
            "give both width and height, or neither (Portrait tiles)",
            path=path,
            field=join(where, "width"),
        )
