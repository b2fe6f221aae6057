"""One parser for recipes: preset files and batch job entries.

:func:`recipe_from_dict` reads a preset's tables and a job-file entry alike (the schema is in
docs/batch.md); a ``preset`` key names a base recipe, loaded with :func:`load_preset`, which
reads a preset file with the same parser. Both live here so that the recipe model
(:mod:`hol2lfd_qt.app.recipe`) stays below them and nothing imports in a circle.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from hol2lfd_qt.app.checks import (
    check_keys,
    expect_int,
    expect_name,
    expect_str,
    expect_table,
    join,
    read_document,
)
from hol2lfd_qt.app.devices import device_model, device_sweep_defaults
from hol2lfd_qt.app.nrsh13 import check_nrsh_table
from hol2lfd_qt.app.recipe import (
    RECIPE_KEYS,
    Recipe,
    override_config,
    resolve_path,
    sweep_from_table,
)
from hol2lfd_qt.app.sources import source_from_table
from hol2lfd_qt.app.specs import (
    COLOURS,
    OutputSpec,
    QuiltSpec,
    check_quilt_fits,
    dataset_from_table,
    output_from_table,
    quilt_from_table,
)
from hol2lfd_qt.errors import Hol2LFDError, PresetError
from hol2lfd_qt.io.nrsh_config import load_config
from hol2lfd_qt.paths import presets_dir

PRESET_FORMAT = 1
_PRESET_KEYS = RECIPE_KEYS | {"format", "description", "version"}


def _config(d: dict, base: Recipe | None, *, path, base_dir: Path, where: str, name: str):
    """(config, config file as written, inline overrides) of a recipe table."""
    f = join(where, "config")
    cfg_t = d.get("config", {})
    if isinstance(cfg_t, str):
        cfg_t = {"file": cfg_t}
    cfg_t = dict(expect_table(cfg_t, path=path, field=f))
    cfg_file = cfg_t.pop("file", "")
    if cfg_file:
        cfg_file = expect_str(cfg_file, path=path, field=join(f, "file"), max_chars=4096)
        try:
            config = load_config(resolve_path(cfg_file, base_dir))
        except Hol2LFDError as err:
            raise PresetError(f"config: {err}", path=path, field=f) from err
    elif base is not None:
        config = base.config
    elif cfg_t:
        config = None  # the inline keys are the whole config
    else:
        raise PresetError("a recipe needs a preset or a config", path=path, field=f)
    config = override_config(config, cfg_t, path=path, field=f, name=name)
    return config, cfg_file, cfg_t


def _files(d: dict, base: Recipe | None, dataset, *, path, base_dir: Path, data_dir, where):
    """(real, imag, hologram name) of a recipe table (None, None when the dataset decides)."""
    if "real" in d or "imag" in d:
        if not (d.get("real") and d.get("imag")):
            raise PresetError("give both 'real' and 'imag'", path=path, field=join(where, "real"))
        fbase = Path(data_dir) if data_dir is not None else base_dir
        real, imag = (
            resolve_path(expect_str(d[k], path=path, field=join(where, k), max_chars=4096), fbase)
            for k in ("real", "imag")
        )
        stem = real.name[: -len("_real.exr")] if real.name.endswith("_real.exr") else real.stem
        return real, imag, stem
    if dataset is not None:
        if data_dir is not None and not dataset.synthetic and not dataset.file:
            return Path(data_dir) / dataset.real, Path(data_dir) / dataset.imag, dataset.name
        return None, None, dataset.name
    if base is not None:
        return base.real, base.imag, base.hologram_name
    raise PresetError(
        "a recipe needs 'real' and 'imag' files, a dataset or a preset",
        path=path,
        field=join(where, "real"),
    )


def _inputs(d: dict, base: Recipe | None, dataset, *, path, base_dir: Path, data_dir, where):
    """(real, imag, hologram name, single-file fields) of a recipe table: an EXR pair
    (:func:`_files`) or one hologram file with its variable and family
    (:func:`hol2lfd_qt.app.sources.source_from_table`; a dataset's ``file`` is looked for
    in ``data_dir``)."""

    single = source_from_table(d, path=path, base_dir=base_dir, data_dir=data_dir, where=where)
    if "hologram" in single:
        real, imag, holo_name = None, None, single["hologram"].stem
    else:
        real, imag, holo_name = _files(
            d, base, dataset, path=path, base_dir=base_dir, data_dir=data_dir, where=where
        )
        if dataset is not None and dataset.file and data_dir is not None and real is None:
            single["hologram"] = Path(data_dir) / dataset.file  # the dataset's one file
        elif base is not None and "dataset" not in d and real == base.real:
            single.setdefault("hologram", base.hologram)
    for key in ("variable", "family"):
        if base is not None:
            single.setdefault(key, getattr(base, key))
    return real, imag, holo_name, single


def _base(d: dict, *, path, base_dir: Path, where: str) -> Recipe | None:
    if not d.get("preset"):
        return None
    ref = expect_str(d["preset"], path=path, field=join(where, "preset"), max_chars=4096)
    cand = resolve_path(ref, base_dir)
    try:
        return load_preset(cand if cand.suffix == ".toml" else ref)
    except PresetError as err:
        raise PresetError(
            f"preset {ref!r:.80}: {err}", path=path, field=join(where, "preset")
        ) from err


def _device(d: dict, base: Recipe | None, *, path, where: str) -> str | None:
    """The recipe's Looking Glass model key (``device``), else the base's."""
    if d.get("device") is None:
        return base.device if base is not None else None
    return device_model(d["device"], path=path, field=join(where, "device")).key


def _nrsh(d: dict, base: Recipe | None, *, path, where: str) -> dict:
    """The ``[nrsh]`` table checked, over ``base``'s (NRSH 13's options)."""
    nrsh = dict(base.nrsh) if base is not None else {}
    if "nrsh" in d:
        at = join(where, "nrsh")
        table = expect_table(d["nrsh"], path=path, field=at)
        nrsh.update(check_nrsh_table(table, path=path, where=at))
    return nrsh


def _parts(d: dict, base: Recipe | None, *, path, where: str):
    """(sweep, quilt, output, colour, nrsh) of a recipe table over ``base``'s."""
    sw, base_quilt = d.get("sweep", {}), base.quilt if base else QuiltSpec()
    if d.get("device") is not None:  # the model's views and quilt unless given here
        if isinstance(sw, dict):
            sw = {**device_sweep_defaults(d["device"]), **sw}
        base_quilt = replace(base_quilt, width=None, height=None)
    sweep = sweep_from_table(
        sw, base.sweep if base else None, path=path, where=join(where, "sweep")
    )
    quilt = quilt_from_table(d.get("quilt", {}), base_quilt, path=path, where=join(where, "quilt"))
    check_quilt_fits(quilt, sweep.cols, sweep.rows, path=path, where=join(where, "quilt"))
    output = output_from_table(
        d.get("output", {}),
        base.output if base else OutputSpec(),
        path=path,
        where=join(where, "output"),
    )
    colour = d.get("colour", base.colour if base is not None else "rgb")
    if colour not in COLOURS:
        raise PresetError(
            f"expected rgb, R, G or B, got {colour!r:.40}", path=path, field=join(where, "colour")
        )
    return sweep, quilt, output, colour, _nrsh(d, base, path=path, where=where)


def recipe_from_dict(
    data: dict,
    *,
    path: str | Path | None = None,
    base_dir: str | Path | None = None,
    data_dir: str | Path | None = None,
    where: str = "",
    defaults: dict | None = None,
) -> Recipe:
    """Build and validate a :class:`Recipe` from a preset's tables or a job-file entry.

    Parameters
    ----------
    data : dict
        The parsed table (see the module docstring for its keys).
    path : path, optional
        The file it came from (named in errors; datasets are looked for beside it).
    base_dir : path, optional
        Folder relative paths (config file, preset, files) start from; default: the
        folder of ``path``, else the current folder.
    data_dir : path, optional
        Folder of the dataset's files (a ``data_dir`` key in ``data`` wins).
    where : str
        Prefix of field names in errors (``"job[2]"``); empty for a preset.
    defaults : dict, optional
        Keys applied under ``data`` (a job file's top-level defaults).

    Returns
    -------
    Recipe

    Raises
    ------
    PresetError
        Any unknown key, wrong type, out-of-range value or missing part, naming the file
        and the dotted field.
    """
    path = Path(path) if path is not None else None
    base_dir = Path(base_dir) if base_dir is not None else (path.parent if path else Path.cwd())
    d = {**(defaults or {}), **expect_table(data, path=path, field=where or "recipe")}
    check_keys(d, RECIPE_KEYS, path=path, field=where)
    if d.get("data_dir"):
        dd = expect_str(d["data_dir"], path=path, field=join(where, "data_dir"), max_chars=4096)
        data_dir = resolve_path(dd, base_dir)
    base = _base(d, path=path, base_dir=base_dir, where=where)
    dataset = base.dataset if base is not None else None
    if "dataset" in d:
        dataset = dataset_from_table(d["dataset"], path=path, where=join(where, "dataset"))
    real, imag, holo_name, single = _inputs(
        d, base, dataset, path=path, base_dir=base_dir, data_dir=data_dir, where=where
    )
    name = d.get("name") or (base.name if base is not None else holo_name)
    name = expect_name(name, path=path, field=join(where, "name"))
    device = _device(d, base, path=path, where=where)
    config, _, _ = _config(d, base, path=path, base_dir=base_dir, where=where, name=name)
    sweep, quilt, output, colour, nrsh = _parts(d, base, path=path, where=where)
    if colour != "rgb" and len(config.wlen) != 3:  # Recipe refuses it: name the field here
        raise PresetError(
            "a single colour needs an RGB config", path=path, field=join(where, "colour")
        )
    try:
        return Recipe(
            name=name,
            config=config,
            sweep=sweep,
            real=real,
            imag=imag,
            quilt=quilt,
            output=output,
            colour=colour,
            hologram_name=holo_name,
            dataset=dataset,
            source=f"{path or '<dict>'}" + (f":{where}" if where else ""),
            path=path if base is None or "dataset" in d or real is not None else base.path,
            device=device,
            nrsh=nrsh,
            **single,
        )
    except PresetError as err:
        raise err.relabel(path=path, field=join(where, err.field or "name"), line=None) from err


@dataclass(frozen=True)
class Preset(Recipe):
    """A :class:`Recipe` with the metadata of a preset file.

    Parameters
    ----------
    description : str
        One line shown in lists.
    version : int
        The preset's own version (not the file format).
    config_file : str
        The config reference as written in the preset (relative), for saving back.
    config_overrides : dict
        NRSH keys given inline in ``[config]`` beside ``file`` (they override the file),
        kept so that saving the preset writes them back.

    Raises
    ------
    PresetError
        No dataset (a preset always names one), or what :class:`Recipe` refuses.
    """

    description: str = ""
    version: int = 1
    config_file: str = ""
    config_overrides: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        super().__post_init__()
        if self.dataset is None:
            raise PresetError("missing", path=self.path, field="dataset")


def preset_from_dict(data: dict, *, path: str | Path | None = None) -> Preset:
    """Build and validate a :class:`Preset` from parsed TOML.

    Parameters
    ----------
    data : dict
        The preset's top-level table.
    path : path, optional
        The preset file (named in errors; relative references start from its folder).

    Returns
    -------
    Preset

    Raises
    ------
    PresetError
        Unknown key, unsupported format, a missing table, or anything
        :func:`~hol2lfd_qt.app.parse.recipe_from_dict` refuses; names the dotted field.
    """
    path = Path(path) if path is not None else None
    if not isinstance(data, dict):
        raise PresetError("expected a table at the top", path=path)
    check_keys(data, _PRESET_KEYS, path=path, field="")
    fmt = data.get("format", PRESET_FORMAT)
    if fmt != PRESET_FORMAT or isinstance(fmt, bool):
        raise PresetError(
            f"unsupported preset format {fmt!r:.40} (this version reads {PRESET_FORMAT})",
            path=path,
            field="format",
        )
    for key in ("name", "dataset", "config", "sweep"):
        if key not in data:
            raise PresetError("missing", path=path, field=key)
    rest = {k: v for k, v in data.items() if k in RECIPE_KEYS}
    recipe = recipe_from_dict(rest, path=path)
    cfg_t = data["config"] if isinstance(data["config"], dict) else {"file": data["config"]}
    config_file = str(cfg_t.get("file", ""))
    overrides = {k: v for k, v in cfg_t.items() if k != "file"} if config_file else {}
    values = {f.name: getattr(recipe, f.name) for f in fields(Recipe)}
    return Preset(
        **values,
        description=expect_str(data.get("description", ""), path=path, field="description"),
        version=expect_int(data.get("version", 1), path=path, field="version", lo=0, hi=2**31),
        config_file=config_file,
        config_overrides=overrides,
    )


def file_exists(p: Path) -> bool:
    """Whether ``p`` is a file (False for a name the file system refuses, e.g. too long).

    Parameters
    ----------
    p : Path

    Returns
    -------
    bool
    """
    try:
        return p.is_file()
    except OSError:  # e.g. a name longer than the file system allows
        return False


def load_preset(path_or_name: str | Path) -> Preset:
    """Load a preset from a file path, or by name from the presets folder.

    Parameters
    ----------
    path_or_name : str or Path
        A ``.toml`` file, or the name of a shipped preset (``"dices4k"``).

    Returns
    -------
    Preset

    Raises
    ------
    PresetError
        Not found, unreadable, not UTF-8, too large or too deep, not valid TOML, or
        invalid (see :func:`preset_from_dict`).
    """
    p = Path(path_or_name)
    if not p.suffix and not file_exists(p):
        try:
            p = presets_dir() / f"{str(path_or_name)[:255]}.toml"
        except FileNotFoundError as err:
            raise PresetError(str(err), path=p) from None
    if not file_exists(p):
        raise PresetError("preset not found", path=str(p)[:300])
    return preset_from_dict(read_document(p, what="preset"), path=p)
