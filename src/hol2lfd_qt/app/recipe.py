"""The recipe: the one description of a rendering job.

Presets, batch job files, the CLI flags and the GUI all produce a :class:`Recipe`, and
:func:`hol2lfd_qt.app.pipeline.run_recipe` runs it (load -> views -> quilt -> send). One
parser, :func:`hol2lfd_qt.app.parse.recipe_from_dict`, reads both a preset's tables and a
job-file entry (the schema is in docs/batch.md)::

    name = "dices4k-wide"              # a plain name (the job's output folder)
    preset = "dices4k"                 # optional base: a preset name or .toml path
    data_dir = "/data/bcom"            # where the dataset's files are
    real = "mine_real.exr"             # explicit files (relative to data_dir)
    imag = "mine_imag.exr"
    hologram = "DeepChess.mat"         # or one hologram file (.mat, .npy/.npz, BMP)
    variable = "cghF"                  # its array (default: the families' names)
    family = "interfere4"              # NRSH dataset tag (default: the loader rules)
    colour = "rgb"                     # rgb | R | G | B (one channel shown grey)
    [dataset]  ...                     # what the files are (presets)
    [config]   file = "x.txt", perc_value = 98     # an NRSH .txt and/or key overrides
    [sweep]    distance_m = 0.0017, cols = 8 ...   # overrides of the base's sweep
    [quilt]    width = 3360, height = 3360, fit = "letterbox", format = "png"
    [output]   name = "", views = true, npy = false, png_compression = "auto"
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from hol2lfd_qt.app.checks import (
    expect_name,
    expect_number,
    expect_numbers,
    expect_str,
    expect_table,
    join,
)
from hol2lfd_qt.app.devices import device_model, layout_for
from hol2lfd_qt.app.fields import check_table
from hol2lfd_qt.app.specs import (
    COLOURS,
    DatasetSpec,
    OutputSpec,
    QuiltSpec,
)
from hol2lfd_qt.errors import Hol2LFDError, PresetError
from hol2lfd_qt.io.nrsh_config import NRSHConfig, override
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.quilt.layout import QuiltLayout
from hol2lfd_qt.synth.demo import demo_files

#: Environment variable naming the folder of the datasets' files (after ``data_dir``).
DATA_DIR_ENV = "HOL2LFD_DATA_DIR"
#: Keys of a recipe table (a preset adds ``format``, ``description`` and ``version``).
RECIPE_KEYS = frozenset(
    {
        "name",
        "preset",
        "data_dir",
        "real",
        "imag",
        "hologram",
        "variable",
        "family",
        "dataset",
        "config",
        "sweep",
        "quilt",
        "output",
        "colour",
        "device",
        "nrsh",
    }
)


@dataclass(frozen=True)
class Recipe:
    """One rendering job: inputs, NRSH config, sweep, quilt target and outputs.

    Parameters
    ----------
    name : str
        A plain name (no path separators, no leading dot): the job's output folder.
    config : NRSHConfig
        Reconstruction config (pitch and wavelengths come from it).
    sweep : SweepParams
        Distance (m), angles (degrees), cols x rows views, aperture, view model, engine.
    real, imag : Path or None
        The EXR pair; None: the dataset's files (see :meth:`hologram_files`).
    quilt, output : QuiltSpec, OutputSpec
        Quilt target and what to write.
    colour : str
        ``rgb``, or one channel ``R``/``G``/``B`` (computed alone, shown grey).
    hologram_name : str
        The hologram's name (and the quilt's when ``output.name`` is empty); default: the
        dataset's name, else ``name``.
    dataset : DatasetSpec or None
        What the files are (presets); None for explicit files.
    source : str
        Where the recipe came from (preset, job file, CLI), for reports.
    path : Path or None
        The file the recipe was read from (its dataset files are looked for beside it).
    hologram : Path or None
        One hologram file instead of an EXR pair (app.sources; ``.mat`` v5-v7.3,
        ``.npy``/``.npz``, BMP families); None: the pair, or the dataset's ``file``.
    variable, family : str
        The array of a ``.mat``/``.npz`` and the NRSH dataset tag ('' : the dataset's,
        else the loader rules).
    device : str or None
        A Looking Glass model key (``hol2lfd_qt.lgp.models``, e.g. ``"go"``; the display
        name works too and is stored as the key): the quilt layout is that model's
        default quilt (see :meth:`layout`); :func:`~hol2lfd_qt.app.devices.device_sweep_defaults` gives the sweep
        it implies. None: the Portrait layout rule.
    nrsh : dict
        NRSH 13's options beyond the BCOM path (a ``[nrsh]`` table checked by
        :func:`hol2lfd_qt.app.nrsh13.check_nrsh_table`: ``resize_fun``, ``clip_min``…);
        empty: none (the config and the family may still ask for NRSH 13 steps).

    Raises
    ------
    PresetError
        ``name`` is not a plain name, ``colour`` is not one of rgb/R/G/B, a single colour
        is asked of a config without three wavelengths, or ``device`` is not a known model.
    """

    name: str
    config: NRSHConfig
    sweep: SweepParams
    real: Path | None = None
    imag: Path | None = None
    quilt: QuiltSpec = field(default_factory=QuiltSpec)
    output: OutputSpec = field(default_factory=OutputSpec)
    colour: str = "rgb"
    hologram_name: str = ""
    dataset: DatasetSpec | None = None
    source: str = field(default="", compare=False)
    path: Path | None = field(default=None, compare=False)
    device: str | None = None
    hologram: Path | None = None
    variable: str = ""
    family: str = ""
    nrsh: dict = field(default_factory=dict)

    def __post_init__(self):
        expect_name(self.name, path=self.path, field="name")
        if self.hologram is not None:
            object.__setattr__(self, "hologram", Path(self.hologram))
        if self.device is not None:
            model = device_model(self.device, path=self.path, field="device")
            object.__setattr__(self, "device", model.key)
        for part in ("real", "imag"):
            v = getattr(self, part)
            if v is not None:
                object.__setattr__(self, part, Path(v))
        if self.colour not in COLOURS:
            raise PresetError(
                f"expected rgb, R, G or B, got {self.colour!r:.40}", path=self.path, field="colour"
            )
        if self.colour != "rgb" and len(self.config.wlen) != 3:
            raise PresetError("a single colour needs an RGB config", path=self.path, field="colour")
        if not self.hologram_name:
            name = self.dataset.name if self.dataset is not None else self.name
            object.__setattr__(self, "hologram_name", name)

    # -- derived --------------------------------------------------------------------------
    @property
    def n_views(self) -> int:
        """Number of views (cols x rows)."""
        return self.sweep.n_views

    @property
    def quilt_name(self) -> str:
        """Base name of the quilt file: ``output.name``, else the hologram's name."""
        return self.output.name or self.hologram_name

    def layout(self) -> QuiltLayout:
        """The quilt layout of this recipe: :func:`~hol2lfd_qt.app.devices.layout_for` of the sweep's cols x rows,
        the ``device`` and the quilt's width/height.

        Returns
        -------
        QuiltLayout
        """
        return layout_for(
            self.sweep.cols,
            self.sweep.rows,
            self.device,
            width=self.quilt.width,
            height=self.quilt.height,
        )

    def hologram_files(self, data_dir: str | Path | None = None) -> tuple[Path, ...]:
        """The (real, imag) EXR paths this recipe reads, or ``(file,)`` for a single-file
        source (``hologram``, or the dataset's ``file``; app.sources reads it).

        Explicit ``hologram`` or ``real``/``imag`` win (``data_dir`` does not move them). Otherwise the
        dataset's file names, looked up in ``data_dir``, else ``$HOL2LFD_DATA_DIR``, else
        beside the recipe's file (else the current folder). A synthetic dataset makes its
        hologram on first use (cached).

        Parameters
        ----------
        data_dir : path, optional
            Folder holding the dataset's files.

        Returns
        -------
        (Path, Path)

        Raises
        ------
        PresetError
            Neither files nor a dataset.
        """
        if self.hologram is not None:
            return (self.hologram,)
        if self.real is not None and self.imag is not None:
            return self.real, self.imag
        ds = self.dataset
        if ds is None:
            raise PresetError("no hologram files and no dataset", path=self.path, field="real")
        if ds.synthetic:
            real, imag, _ = demo_files(ds.size, ds.seed)
            return real, imag
        base = data_dir_for(data_dir, self.path)
        if ds.file:
            return (base / ds.file,)
        return base / ds.real, base / ds.imag

    def with_files(self, data_dir: str | Path | None = None) -> Recipe:
        """This recipe with ``real``/``imag`` resolved (see :meth:`hologram_files`).

        Parameters
        ----------
        data_dir : path, optional
            Folder holding the dataset's files.

        Returns
        -------
        Recipe
            A copy with explicit ``real`` and ``imag``.

        Raises
        ------
        PresetError
            Neither files nor a dataset.
        """
        files = self.hologram_files(data_dir)
        if len(files) == 1:
            return replace(self, hologram=files[0])
        real, imag = files
        return replace(self, real=real, imag=imag)

    def parameters(self) -> dict:
        """Everything that determines this recipe's output bytes (JSON-ready, no paths).

        The input files enter a batch manifest by checksum, not by path, so moving the
        data does not force a re-render.

        Returns
        -------
        dict
            Hologram name, config (without its path), sweep, quilt, output and colour.
        """
        cfg = self.config.to_dict()
        cfg.pop("path", None)
        cfg = {k: list(v) if isinstance(v, tuple) else v for k, v in cfg.items()}
        return {
            "hologram_name": self.hologram_name,
            "config": cfg,
            "sweep": self.sweep.to_dict(),
            "quilt": {f.name: getattr(self.quilt, f.name) for f in fields(QuiltSpec)},
            "output": {f.name: getattr(self.output, f.name) for f in fields(OutputSpec)},
            "colour": self.colour,
            **({"device": self.device} if self.device is not None else {}),
            **{k: v for k, v in self._source_parameters().items() if v},
            **({"nrsh": dict(self.nrsh)} if self.nrsh else {}),
        }

    @property
    def family_tag(self) -> str:
        """The NRSH dataset tag: the recipe's ``family``, the ``[nrsh]`` table's, the
        dataset's, else '' (the hologram's own then)."""
        return self.family or self.nrsh.get("family", "") or getattr(self.dataset, "family", "")

    def _source_parameters(self) -> dict:
        """The variable and family read (they change the views); empty for EXR pairs."""
        ds = self.dataset
        return {k: getattr(self, k) or getattr(ds, k, "") for k in ("variable", "family")}

    def key(self) -> str:
        """SHA-256 of :meth:`parameters` in canonical JSON: changes when any parameter does.

        Returns
        -------
        str
            64 hexadecimal digits.
        """
        text = json.dumps(self.parameters(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def replace(self, **changes) -> Recipe:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        Recipe

        Raises
        ------
        PresetError
            The changed recipe is not valid (see :class:`Recipe`).
        """
        return replace(self, **changes)

    def with_sweep(self, **changes) -> Recipe:
        """This recipe with some sweep parameters changed (e.g. ``h_range_deg=(-10, 10)``).

        Parameters
        ----------
        **changes
            :class:`SweepParams` field names and their new values.

        Returns
        -------
        Recipe
        """
        return replace(self, sweep=self.sweep.replace(**changes))


def data_dir_for(data_dir: str | Path | None, recipe_path: Path | None) -> Path:
    """The folder of a dataset's files: ``data_dir``, else ``$HOL2LFD_DATA_DIR``, else the
    folder of the recipe's file, else the current folder.

    Parameters
    ----------
    data_dir : path, optional
        Folder given by the caller; wins when given.
    recipe_path : Path or None
        The file the recipe was read from.

    Returns
    -------
    Path
    """
    if data_dir is not None:
        return Path(data_dir).expanduser()
    env = os.environ.get(DATA_DIR_ENV)
    if env:
        return Path(env).expanduser()
    return recipe_path.parent if recipe_path is not None else Path.cwd()


# -- parsing ----------------------------------------------------------------------------------


def sweep_from_table(sw, base: SweepParams | None, *, path, where: str = "sweep") -> SweepParams:
    """``base`` (or nothing) with the values of a sweep table, as :class:`SweepParams`.

    Parameters
    ----------
    sw : dict
        The sweep table (keys of :class:`SweepParams`; distance in metres, angles in degrees).
    base : SweepParams or None
        The values the table overrides; None: the table must be complete.
    path : Path or None
        The document, for the messages.
    where : str
        Dotted name of the table, for the messages.

    Returns
    -------
    SweepParams

    Raises
    ------
    PresetError
        A wrong type, a value out of range, an unknown key or a missing distance; the
        dotted field is named.
    """
    sw = check_table(expect_table(sw, path=path, field=where), path=path, where=where)
    d = {**(base.to_dict() if base is not None else {}), **sw}
    if "distance_m" not in d:
        raise PresetError("missing", path=path, field=join(where, "distance_m"))
    return SweepParams.from_dict(d)  # every value checked above, by the same fields


def _override_value(v: Any, *, path, field: str):
    """A TOML/JSON override value checked (a number, a list of numbers or a word)."""
    if isinstance(v, bool):
        return v
    if isinstance(v, int | float):
        return expect_number(v, path=path, field=field)
    if isinstance(v, list):
        return expect_numbers(v, path=path, field=field)
    s = expect_str(v, path=path, field=field, max_chars=1000)
    if any(c in s for c in "\n\r:#") or not s.strip():
        raise PresetError(
            f"expected a number, a list of numbers or a word, got {s!r:.60}", path=path, field=field
        )
    return s


def override_config(base: NRSHConfig | None, overrides: dict, *, path, field: str, name: str):
    """``base`` with NRSH keys overridden (or, without a base, a config from the keys alone).

    The values go through the config parser's own key rules and value checks
    (:func:`hol2lfd_qt.io.nrsh_config.override`), not through NRSH text.

    Parameters
    ----------
    base : NRSHConfig or None
        The config whose keys are overridden; returned as is when there are no overrides.
    overrides : dict
        NRSH keys and their values (numbers, lists of numbers or words).
    path : Path or None
        The document, for the messages (and the config's path without a base).
    field : str
        Dotted name of the config table, for the messages.
    name : str
        The config's name without a base.

    Returns
    -------
    NRSHConfig

    Raises
    ------
    PresetError
        An override that is not a number, list or word; the result not a valid config.
    """
    if base is not None and not overrides:
        return base
    for k in overrides:
        if not str(k).replace("_", "").isalnum():
            raise PresetError(
                f"not an NRSH key: {str(k)!r:.60}", path=path, field=join(field, str(k)[:60])
            )
    values = {k: _override_value(v, path=path, field=join(field, k)) for k, v in overrides.items()}
    try:
        return override(base, values, path=path, name=name)
    except Hol2LFDError as err:
        raise PresetError(f"config: {err}", path=path, field=field) from err


def resolve_path(p: str, base: Path) -> Path:
    """``p`` with ``~`` expanded, relative to ``base`` unless absolute.

    Parameters
    ----------
    p : str
        A path as written in a document.
    base : Path
        The folder relative paths start from.

    Returns
    -------
    Path
    """
    q = Path(p).expanduser()
    return q if q.is_absolute() else base / q
