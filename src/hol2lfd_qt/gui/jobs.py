"""The work the pages run in worker threads, as plain Qt-free functions.

Loading an EXR pair with its config, resolving a preset's files in the data folder,
rendering preview views (:class:`PreviewSession`), autofocus, and the adapters between
the batch runner and its page. Each is a function (or a Progress generator) that a
:mod:`~hol2lfd_qt.gui.workers` runs; none imports Qt.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hol2lfd_qt.app.focus import autofocus
from hol2lfd_qt.app.loading import load_pair
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.app.sources import load_source, recipe_source
from hol2lfd_qt.app.views import Previewer
from hol2lfd_qt.batch import jobs_from_args
from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io.exr import check_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, load_config

if TYPE_CHECKING:
    from hol2lfd_qt.app.views import SweepParams
    from hol2lfd_qt.hologram import Hologram
    from hol2lfd_qt.io.nrsh_config import NRSHConfig


def load_inputs(
    real, imag, config_path=None, preset=None, data_dir=None, *, variable=None, family=None
):
    """Read the hologram with the config's pitch and wavelengths: ``(hologram, config)``.

    ``real`` and ``imag`` are an EXR pair; ``imag`` None means ``real`` is one hologram
    file (.mat, .npy/.npz, a BMP family file: app.sources, with ``variable`` and
    ``family``, else the preset's dataset's). The config comes from ``config_path``, else
    from ``preset``, else NRSH defaults around the file's (else BCOM's) sampling. Raises the
    io errors (HologramFileError, ConfigError) unchanged, so the window can show them.
    """

    preset_cfg = getattr(getattr(preset, "config", None), "path", None)
    if (
        config_path
        and preset_cfg is not None
        and Path(config_path).resolve() == Path(preset_cfg).resolve()
    ):
        cfg = preset.config  # keeps the preset's inline overrides of its config file
    elif config_path:
        cfg = load_config(config_path)
    elif preset is not None:
        cfg = preset.config
    else:
        cfg = None
    name = None
    ds = getattr(preset, "dataset", None)
    if preset is not None:
        p_first = preset.hologram_files(data_dir)[0]
        if Path(p_first).resolve() == Path(real).resolve():
            name = preset.hologram_name
        else:
            ds = None
    if imag is not None:
        check_pair(real, imag)
        return load_pair(real, imag, cfg, name=name)  # the one loader the CLI and batch use

    variable = variable or (ds.variable if ds is not None else "") or None
    family = family or (ds.family if ds is not None else "") or None
    holo = load_source(real, variable=variable, family=family, config=cfg, name=name)
    if cfg is None:
        cfg = NRSHConfig(wlen=holo.wavelengths, pixel_pitch=holo.pitch, name=holo.name)
    return holo, cfg


def preset_files(preset, data_dir: str | Path | None = None) -> tuple[Path, ...]:
    """The preset's files, checked to exist: ``(real, imag)`` of an EXR pair, or
    ``(file,)`` of a single-file dataset (.mat, .npy, BMP).

    The files are looked up by the preset (``data_dir``, else ``$HOL2LFD_DATA_DIR``, else
    beside the preset file; a synthetic demo is made on first use).

    Raises
    ------
    HologramFileError
        Naming every missing file and the folder it was looked for in.
    """
    files = tuple(Path(p) for p in preset.hologram_files(data_dir))
    missing = [p for p in files if not p.exists()]
    if missing:
        names = " and ".join(p.name for p in missing)
        folders = sorted({str(p.parent) for p in missing})
        raise HologramFileError(
            f"preset {preset.name}: {names} not found in {', '.join(folders)} "
            "(choose the folder holding them as the data folder on the Input page, "
            "or pass --data-dir / set HOL2LFD_DATA_DIR)",
            *missing,
        )
    return files


def open_preset(source, data_dir: str | Path | None = None, cancel=None):
    """Load a preset (a name, a file or a Preset) and find its files: ``(preset, real,
    imag)``; ``imag`` is None for a single-file dataset (``real`` is that file)."""

    preset = load_preset(source) if isinstance(source, str | Path) else source
    files = preset_files(preset, data_dir)
    real, imag = files[0], (files[1] if len(files) == 2 else None)
    check_preset_size(preset, real, imag, data_dir)
    return preset, real, imag


def check_preset_size(preset, real, imag, data_dir=None) -> None:
    """Refuse a file whose size is not the preset's dataset's (as ``presets check``
    reports it): its distance and angles are made for that size, so the sweep would fail
    later with an angle message. Raises HologramFileError naming the file."""
    ds = getattr(preset, "dataset", None)
    if ds is None or not all(isinstance(n, int) for n in (ds.width, ds.height)):
        return  # "unknown": nothing to compare
    if imag is not None:
        ri, _ = check_pair(real, imag)
        width, height = ri.width, ri.height
    else:
        card = recipe_source(preset, data_dir).describe()
        width, height = card["width"], card["height"]
    if (width, height) != (ds.width, ds.height):
        raise HologramFileError(
            f"{Path(real).name} is {width} × {height}, but preset {preset.name} is "
            f"made for {ds.width} × {ds.height} (its distance and angles would not fit): "
            "choose the preset's own files in the data folder, or load the file without "
            "a preset",
            Path(real),
        )


class PreviewSession:
    """Renders single preview views with the fast path, keeping its set-up between calls.

    One :class:`hol2lfd_qt.optics.preview.Previewer` for final views and one with
    ``oversample=1`` (half the output samples) for *coarse* views while the slider is
    dragged, built once per (hologram, config, distance); both use the clip levels of the
    first final preview (so brightness does not jump), reset when the aperture or view
    model changes. Called from one worker thread at a time.
    """

    def __init__(self):
        self._key: tuple | None = None
        self._look: tuple | None = None
        self._previewers: dict = {}
        self.engine_name = "fast preview"

    def reset(self) -> None:
        self._key = None
        self._previewers = {}

    def render(
        self,
        hologram: Hologram,
        config: NRSHConfig,
        params: SweepParams,
        h_angle_deg: float,
        v_angle_deg: float,
        *,
        coarse: bool = False,
        cancel=None,
    ) -> np.ndarray:
        """The view at (θ, φ) as a float image in [0, 1], (h, w, C)."""

        key = (id(hologram), id(config), params.distance_m)
        if self._key != key:
            self._previewers = {}
            self._key = key
            self._look = None
        look = (params.aperture_deg, params.view)
        if self._look != look:
            for pv in self._previewers.values():
                pv.reset_levels()
            self._look = look
        kind = "coarse" if coarse else "fine"
        if kind not in self._previewers:
            self._previewers[kind] = Previewer(
                hologram, config, distance_m=params.distance_m, oversample=1.0 if coarse else None
            )
        pv = self._previewers[kind]
        fine = self._previewers.get("fine")
        if coarse and fine is not None and fine.levels is not None:
            pv.levels = fine.levels
        out = pv.render(
            h_angle_deg=h_angle_deg,
            v_angle_deg=v_angle_deg,
            aperture_deg=params.aperture_deg,
            view=params.view,
            cancel=cancel,
        )
        return out.image


#: autofocus searches z within these factors of the current distance
FOCUS_RANGE = (0.5, 1.5)


def autofocus_range(distance_m: float) -> tuple[float, float]:
    """The z range autofocus searches around ``distance_m`` (metres, min < max)."""
    a, b = (distance_m * f for f in FOCUS_RANGE)
    return (min(a, b), max(a, b))


def run_autofocus(hologram, config, params, roi=None, *, cancel=None):
    """Autofocus (a Progress generator returning a FocusResult) around ``params.distance_m``.

    The metric uses the hologram's whole band (ψ = 0): the sweep's small synthetic
    aperture has too little resolution to rank distances on small holograms. ``roi``
    (x0, y0, x1, y1 fractions, y down) restricts it to a part of the picture — the part the
    preview is zoomed on."""

    kwargs = {"roi": tuple(roi)} if roi is not None else {}
    return (
        yield from autofocus(
            hologram,
            config,
            z_range_m=autofocus_range(params.distance_m),
            aperture_deg=0.0,
            cancel=cancel,
            **kwargs,
        )
    )


# -- batch adapters (the batch runner's jobs, events and report, as the batch page shows them)


def batch_jobs(source, data_dir=None, cancel=None):
    """The jobs (recipes) of one preset, preset file or job file, their files looked up in
    ``data_dir``; raises HologramFileError naming the files that are missing and where."""

    jobs = jobs_from_args([str(source)], data_dir=data_dir)
    for job in jobs:
        missing = [Path(p) for p in job.hologram_files(data_dir) if not Path(p).exists()]
        if missing:
            names = " and ".join(p.name for p in missing)
            folders = ", ".join(sorted({str(p.parent) for p in missing}))
            raise HologramFileError(
                f"job {job.name}: {names} not found in {folders} (choose the folder "
                "holding them as the data folder)",
                *missing,
            )
    return jobs


#: what a GUI user does about a job whose views fall outside its hologram (the error's
#: own text names the command line's flag)
OUT_OF_BOUNDS_ADVICE = (
    "some views fall outside the hologram: tick “Skip views outside the hologram” "
    "below and Run all again, or narrow the preset's angles (Parameters page: “Use the "
    "largest valid angle”)"
)


#: the same, when the largest angle that fits is known (the Batch page's button uses it)
FIT_ADVICE = (
    "some views fall outside the hologram (the largest horizontal angle that fits: "
    "±{mx:g}°): “Use the angles that fit” narrows this job's sweep to it, or tick “Skip "
    "views outside the hologram”; then Run all again"
)


def fitting_range(h_range_deg: tuple[float, float], max_angle_deg: float) -> tuple[float, float]:
    """A sweep's horizontal range narrowed to ±``max_angle_deg`` (each end clamped, the
    bound rounded down to 0.01°, as the Parameters page's “Use the largest valid angle”).

    Parameters
    ----------
    h_range_deg : (float, float)
        The job's θ range.
    max_angle_deg : float
        The largest horizontal angle that fits (the error's).

    Returns
    -------
    (float, float)

    >>> fitting_range((-60.0, 60.0), 17.4567), fitting_range((-60.0, 5.0), 17.4567)
    ((-17.45, 17.45), (-17.45, 5.0))
    """
    mx = math.floor(float(max_angle_deg) * 100) / 100
    lo, hi = h_range_deg
    return max(float(lo), -mx), min(float(hi), mx)


def job_result_text(rep, out_dir) -> str:
    """What the batch table shows for a finished job: its quilt file, or why it failed
    (told by the error's class, not its text, where the window has its own remedy)."""
    if rep.state == "failed" and getattr(rep, "error_type", "") == "ApertureOutOfBounds":
        mx = getattr(rep, "max_angle_deg", None)
        return OUT_OF_BOUNDS_ADVICE if mx is None else FIT_ADVICE.format(mx=mx)
    if rep.state in ("failed", "cancelled"):
        return rep.reason or rep.state
    files = [o.file if hasattr(o, "file") else o.get("file") for o in rep.outputs]
    quilts = [f for f in files if f and "_qs" in Path(f).name and not f.endswith(".json")]
    if quilts:
        return str(Path(out_dir) / quilts[0])
    if files:
        return str(Path(out_dir) / Path(files[0]).parent)
    return rep.reason or rep.state


def batch_event(ev, out_dir):
    """(job name, state, fraction or None, result text or None) of a batch event, or None."""
    rep = ev.payload
    if rep is None or not hasattr(rep, "name"):
        return None
    frac = rep.views_done / rep.views_total if rep.views_total else None
    if rep.state in ("rendered", "skipped"):
        frac = 1.0
    result = (
        job_result_text(rep, out_dir)
        if rep.state in ("rendered", "skipped", "failed", "cancelled")
        else None
    )
    return rep.name, rep.state, frac, result
