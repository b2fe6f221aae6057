"""Hologram sources as the routes ask for them: one file (or pair) to open, its dataset
card, its hologram with the config's sampling (:mod:`hol2lfd_qt.io.source`), and the
family holograms of ``hol2lfd synth --family`` (:mod:`hol2lfd_qt.synth.families`).

``hol2lfd info``, the ``--hologram/--variable/--family`` options, presets with a
``dataset.file``, the CTC commands and the GUI's Input page come here.
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.app.checks import expect_str, join
from hol2lfd_qt.errors import Hol2LFDError, HologramFileError, ParameterError, PresetError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.families import FAMILIES, SYNTH_FAMILIES, VARIABLES, check_family
from hol2lfd_qt.io.source import FORMATS, HologramSource, open_source
from hol2lfd_qt.progress import Progress
from hol2lfd_qt.synth.families import write_family as write

__all__ = [
    "FAMILIES",
    "FORMATS",
    "SYNTH_FAMILIES",
    "VARIABLES",
    "HologramSource",
    "check_family",
    "describe_lines",
    "load_source",
    "open_dropped",
    "open_source",
    "write_family",
]


def write_family(family: str, out_dir, *, size: int = 256, seed: int = 0) -> dict:
    """A small hologram of ``family`` in its file layout, with its NRSH config
    (:func:`hol2lfd_qt.synth.families.write_family`, imported when used).

    Parameters
    ----------
    family : str
        One of :data:`SYNTH_FAMILIES`.
    out_dir : path
    size : int
    seed : int

    Returns
    -------
    dict
        ``files``, ``config``, ``tag``, ``distance_m``, ``name``.
    """

    return write(family, out_dir, size=size, seed=seed)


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

    Parameters
    ----------
    path, imag : path
        The file (or the pair's first file, and its second).
    variable, family : str, optional
        See :func:`open_source`.
    config : NRSHConfig, optional
        Sampling (checked against the file's).
    name : str, optional
        Hologram name.

    Returns
    -------
    Hologram
        Its ``kind`` (complex, real, binary) and ``family`` as the file has them.
    """
    src = open_source(path, imag, variable=variable, family=family)
    return src.load(config, name=name)


def open_dropped(paths, *, variable: str | None = None, family: str | None = None):
    """The source of what was dropped on (or chosen in) the Input page: one file, a
    folder, a pair (EXR real/imag, BMP ampli/phase) or a WUT R/G/B set of three.

    Parameters
    ----------
    paths : sequence of path
        1 to 3 paths.
    variable, family : str, optional
        See :func:`open_source`.

    Returns
    -------
    HologramSource

    Raises
    ------
    HologramFileError
        No path, more than 3, or three that are not one WUT set (naming them).
    """

    ps = [Path(p) for p in paths]
    if not 1 <= len(ps) <= 3:
        raise HologramFileError(
            f"expected 1 to 3 files (a hologram file, a pair or a WUT R/G/B set), got {len(ps)}",
            *ps,
        )
    if len(ps) == 3:
        src = open_source(ps[0], variable=variable, family=family)
        if sorted(src.paths) != sorted(ps):
            raise HologramFileError(
                f"{', '.join(p.name for p in ps)}: three files must be one WUT _R/_G/_B set",
                *ps,
            )
        return src
    return open_source(ps[0], ps[1] if len(ps) == 2 else None, variable=variable, family=family)


def describe_lines(card: dict) -> list[str]:
    """The dataset card (:meth:`HologramSource.describe`) as text lines for ``info``.

    Parameters
    ----------
    card : dict

    Returns
    -------
    list of str
    """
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


# -- recipes -------------------------------------------------------------------------------


def check_source_text(key: str, value, *, path, field: str) -> str:
    """A recipe's or dataset's ``variable`` (a dotted MATLAB name) or ``family`` (a known
    tag), checked.

    Parameters
    ----------
    key : str
        ``variable`` or ``family``.
    value : object
    path : Path or None
    field : str
        Dotted field, for the messages.

    Returns
    -------
    str

    Raises
    ------
    PresetError
        Naming the file and field.
    """
    import re

    if not isinstance(value, str):
        raise PresetError(f"expected a string, got {value!r:.60}", path=path, field=field)
    if key == "family":
        try:
            return check_family(value, field=field)
        except ParameterError as err:
            raise err.relabel(PresetError, path=path, field=field) from None
    if value and not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*", value):
        raise PresetError(
            f"expected a variable name such as CGH.Hol, got {value!r:.60}", path=path, field=field
        )
    return value


def source_from_table(d: dict, *, path, base_dir: Path, data_dir, where: str) -> dict:
    """The ``hologram``, ``variable`` and ``family`` keys of a recipe table (only those
    given), the file resolved against ``data_dir`` else ``base_dir``.

    Parameters
    ----------
    d : dict
        The recipe table.
    path : Path or None
    base_dir : Path
    data_dir : path or None
    where : str
        Prefix of the field names.

    Returns
    -------
    dict
        ``hologram`` (Path), ``variable``, ``family``: those given.

    Raises
    ------
    PresetError
        ``hologram`` beside ``real``/``imag``; a bad variable name or family tag.
    """

    out: dict = {}
    if d.get("hologram"):
        f = join(where, "hologram")
        if d.get("real") or d.get("imag"):
            raise PresetError("give either 'hologram' or 'real' and 'imag'", path=path, field=f)
        ref = expect_str(d["hologram"], path=path, field=f, max_chars=4096)
        p = Path(ref).expanduser()  # as app.recipe.resolve_path
        out["hologram"] = p if p.is_absolute() else Path(data_dir or base_dir) / p
    for key in ("variable", "family"):
        if key in d:
            out[key] = check_source_text(key, d[key], path=path, field=join(where, key))
    return out


def recipe_source(recipe, data_dir=None) -> HologramSource:
    """The :class:`HologramSource` a single-file recipe reads (its ``hologram``, else its
    dataset's ``file``), with the recipe's (else the dataset's) variable and family.

    Parameters
    ----------
    recipe : Recipe
    data_dir : path, optional

    Returns
    -------
    HologramSource
    """
    (path,) = recipe.hologram_files(data_dir)
    ds = recipe.dataset
    variable = recipe.variable or (ds.variable if ds is not None else "") or None
    family = recipe.family or (ds.family if ds is not None else "") or None
    return open_source(path, variable=variable, family=family)


def load_recipe_source(recipe, data_dir=None) -> Hologram:
    """The hologram of a single-file recipe with its config's sampling (checked against
    the file's), named ``recipe.hologram_name``; kind and family as the file has them.

    Parameters
    ----------
    recipe : Recipe
    data_dir : path, optional

    Returns
    -------
    Hologram
    """
    return recipe_source(recipe, data_dir).load(recipe.config, name=recipe.hologram_name)


#: A dataset value the preset could not establish (the same text as app.specs.UNKNOWN).
UNKNOWN = "unknown"


def check_file_dataset(ds, path: Path, *, checksums: bool = True):
    """``hol2lfd presets check`` for a single-file dataset (a generator of Progress): the
    file exists and opens, its variable, family, width, height, channels, byte size and
    SHA-256 are as the preset says.

    Parameters
    ----------
    ds : DatasetSpec
    path : Path
        The dataset's file in the data folder.
    checksums : bool
        Also compare the SHA-256.

    Returns
    -------
    list of (item, ok, message, path)
        ``ok`` is None where the preset marks the value unknown (app.presets makes them
        FileCheck records).
    """
    import hashlib

    def compare(item, want, got, what=""):
        if want in (UNKNOWN, ""):
            return (item, None, f"{got}{what} (expected value unknown)", path)
        return (item, got == want, f"{got}{what}, expected {want}", path)

    total = 3 + int(checksums)
    yield Progress("check", 0, total, f"looking for {path.name}")
    found = path.is_file()
    out = [("file.exists", found, f"{path} {'found' if found else 'not found'}", path)]
    if not found:
        return out
    yield Progress("check", 1, total, "reading the file's header")
    try:
        src = open_source(path, variable=ds.variable or None)
    except Hol2LFDError as err:
        return [*out, ("file.opens", False, str(err), path)]
    h, w, c = src.shape
    what = f"{src.format}, {src.variable or 'no variable'}, {w}x{h}, {c} channel(s), {src.kind}"
    out.append(("file.opens", True, what, path))
    out.append(compare("file.variable", ds.variable, src.variable))
    out.append(compare("file.family", ds.family, src.family))
    for item, want, got in (("file.width", ds.width, w), ("file.height", ds.height, h)):
        out.append(compare(item, want, got))
    out.append(compare("file.channels", ds.channels, c))
    yield Progress("check", 2, total, "file size")
    out.append(compare("file.bytes", ds.bytes_file, path.stat().st_size, " bytes"))
    if checksums:
        digest = hashlib.sha256()
        with open(path, "rb") as fh:
            while block := fh.read(1 << 22):
                digest.update(block)
        want = ds.sha256_file.lower() if ds.sha256_file != UNKNOWN else UNKNOWN
        out.append(compare("file.sha256", want, digest.hexdigest()))
        yield Progress("check", 3, total, f"sha256 {path.name}")
    return out
