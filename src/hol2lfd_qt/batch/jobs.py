"""Batch jobs: what to render, from presets, job files or a folder of EXR pairs.

A job is a :class:`~hol2lfd_qt.app.recipe.Recipe` with its files resolved (``Job`` is the
same class): one hologram, its NRSH config, the sweep and the outputs. A batch is a list
of jobs with unique names; each job's outputs go to ``<out_dir>/<job name>/``.

Job files (TOML or JSON) list jobs; each entry is read by the recipe parser
(:func:`~hol2lfd_qt.app.parse.recipe_from_dict`, the same as a preset's tables; schema in
docs/batch.md)::

    format = 1
    data_dir = "/data/bcom"            # optional default for every job

    [[job]]
    name = "dices4k"                   # optional: defaults to the preset's name
    preset = "dices4k"                 # name in presets/ or a path (relative to this file)

    [[job]]
    name = "dices4k-wide"
    preset = "dices4k"
    sweep = { h_range_deg = [-22.0, 22.0] }      # overrides of the preset's sweep
    config = { perc_value = 98 }                   # overrides of NRSH config keys

    [[job]]
    name = "mine"
    real = "mine_real.exr"             # relative to data_dir, else to this file
    imag = "mine_imag.exr"
    config = { file = "mine.txt" }     # an NRSH .txt (plus optional key overrides)
    sweep = { distance_m = 0.0017, cols = 4, rows = 2 }

JSON: the same structure, ``{"format": 1, "jobs": [{...}, ...]}``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from hol2lfd_qt.app.checks import read_document
from hol2lfd_qt.app.parse import recipe_from_dict
from hol2lfd_qt.app.presets import Preset, load_preset
from hol2lfd_qt.app.recipe import RECIPE_KEYS, Recipe
from hol2lfd_qt.errors import PresetError
from hol2lfd_qt.io.exr import find_pairs

JOB_FILE_FORMAT = 1
#: Names a job cannot take: the batch's own files in the output folder.
RESERVED_NAMES = frozenset({"batch-report.json", "hol2lfd-manifest.json"})
#: Most jobs one job file may list.
MAX_JOBS = 10_000

#: A batch job is a recipe (with its files resolved).
Job = Recipe


def _check_job_name(job: Recipe, *, path=None, field: str = "name") -> Recipe:
    if job.name.lower() in RESERVED_NAMES:
        raise PresetError(
            f"{job.name!r} is reserved for the batch's own files; choose another name",
            path=path,
            field=field,
        )
    return job


def job_from_preset(
    preset: Preset, *, data_dir: str | Path | None = None, name: str | None = None
) -> Recipe:
    """The job a preset describes, its files looked up in ``data_dir``.

    Parameters
    ----------
    preset : Preset
    data_dir : path, optional
        Folder of the dataset's files (see :meth:`Recipe.hologram_files`; a synthetic
        preset makes its hologram on first use).
    name : str, optional
        Job name (default: the preset's).

    Returns
    -------
    Recipe
        A plain :class:`Recipe` (not a Preset) with ``real``/``imag`` set.
    """
    real, imag = preset.hologram_files(data_dir)
    values = {f: getattr(preset, f) for f in Recipe.__dataclass_fields__}
    values.update(real=real, imag=imag, source=str(preset.path or preset.name))
    if name is not None:
        values["name"] = name
    return _check_job_name(Recipe(**values))


def jobs_from_folder(folder: str | Path, preset: Preset | str | Path) -> list[Recipe]:
    """One job per ``*_real.exr``/``*_imag.exr`` pair in ``folder``, all with ``preset``'s
    config, sweep and outputs; each job (and its quilt) is named after the pair's stem.

    Raises
    ------
    PresetError
        Not a folder, no pairs in it, or a bad preset.
    """

    folder = Path(folder)
    if not folder.is_dir():
        raise PresetError("not a folder", path=folder)
    if not isinstance(preset, Preset):
        preset = load_preset(preset)
    jobs = []
    for real, imag in find_pairs(folder):
        stem = real.name[: -len("_real.exr")]
        job = Recipe(
            name=stem,
            config=preset.config,
            sweep=preset.sweep,
            real=real,
            imag=imag,
            quilt=preset.quilt,
            output=replace(preset.output, name=stem),
            colour=preset.colour,
            hologram_name=stem,
            source=f"{folder} with preset {preset.name}",
        )
        jobs.append(_check_job_name(job))
    if not jobs:
        raise PresetError("no *_real.exr / *_imag.exr pairs found", path=folder)
    return jobs


def job_from_dict(
    d: dict,
    *,
    base_dir: Path,
    path: Path | None = None,
    where: str = "job",
    defaults: dict | None = None,
) -> Recipe:
    """Build one job from a job-file entry (the recipe parser, then the files resolved).

    Raises
    ------
    PresetError
        What :func:`~hol2lfd_qt.app.parse.recipe_from_dict` refuses, or a reserved name.
    """
    recipe = recipe_from_dict(d, path=path, base_dir=base_dir, where=where, defaults=defaults)
    return _check_job_name(recipe.with_files(), path=path, field=f"{where}.name")


def load_job_file(path: str | Path) -> list[Recipe]:
    """Read a TOML or JSON job file (see the module docstring).

    Raises
    ------
    PresetError
        Unreadable, too large, not UTF-8, too deep, not valid TOML/JSON, no jobs, more
        than :data:`MAX_JOBS` jobs, a bad entry, or two jobs of one name.
    """
    path = Path(path)
    data = read_document(path, what="job file")
    fmt = data.get("format", JOB_FILE_FORMAT)
    if fmt != JOB_FILE_FORMAT or isinstance(fmt, bool):
        raise PresetError(f"unsupported job file format {fmt!r:.40}", path=path, field="format")
    entries = data.get("job", data.get("jobs"))
    if not isinstance(entries, list) or not entries:
        raise PresetError(
            'expected a non-empty list of jobs ([[job]] tables or "jobs": [...])',
            path=path,
            field="job",
        )
    if len(entries) > MAX_JOBS:
        raise PresetError(
            f"{len(entries)} jobs; a job file lists at most {MAX_JOBS}", path=path, field="job"
        )
    defaults = {k: v for k, v in data.items() if k not in ("format", "job", "jobs")}
    for k in defaults:
        if k not in RECIPE_KEYS - {"name"}:
            raise PresetError("unknown key", path=path, field=str(k)[:200])
    jobs = []
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise PresetError("expected a table", path=path, field=f"job[{i}]")
        jobs.append(
            job_from_dict(
                entry, base_dir=path.parent, path=path, where=f"job[{i}]", defaults=defaults
            )
        )
    return check_unique(jobs, path=path)


def check_unique(jobs: list[Recipe], *, path=None) -> list[Recipe]:
    """Raise :class:`PresetError` if two jobs share a name, or names that differ only in
    case (they would share a folder; on a case-insensitive file system, macOS's and
    Windows' default, ``a`` and ``A`` are one folder)."""
    seen: dict[str, Recipe] = {}
    for j in jobs:
        first = seen.get(j.name.casefold())
        if first is not None and first.name == j.name:
            raise PresetError(
                f"two jobs are named {j.name!r} ({first.source} and {j.source}); "
                "give one a different 'name'",
                path=path,
                field="name",
            )
        if first is not None:
            raise PresetError(
                f"jobs {first.name!r} ({first.source}) and {j.name!r} ({j.source}) differ "
                "only in case: on a case-insensitive file system they would share one "
                "folder; give one a different 'name'",
                path=path,
                field="name",
            )
        seen[j.name.casefold()] = j
    return jobs


def _is_job_file(p: Path) -> bool:
    data = read_document(p, what="job file or preset")
    return "job" in data or "jobs" in data


def jobs_from_args(
    items, *, preset: str | Path | None = None, data_dir: str | Path | None = None
) -> list[Recipe]:
    """The jobs named on the ``hol2lfd batch`` command line.

    Each item is a job file (``.toml`` with ``[[job]]`` tables, or ``.json``), a preset
    (name or ``.toml`` preset file, its files looked up in ``data_dir``), or a folder of
    EXR pairs (needs ``preset``).

    Raises
    ------
    PresetError
        A bad job file or preset, a folder without ``preset``, duplicate names.
    """
    jobs: list[Recipe] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            if preset is None:
                raise PresetError("a folder of EXR pairs needs --preset NAME", path=p)
            jobs.extend(jobs_from_folder(p, preset))
        elif p.suffix.lower() == ".json" or (
            p.suffix.lower() == ".toml" and p.is_file() and _is_job_file(p)
        ):
            jobs.extend(load_job_file(p))
        else:
            jobs.append(job_from_preset(load_preset(item), data_dir=data_dir))
    return check_unique(jobs)
