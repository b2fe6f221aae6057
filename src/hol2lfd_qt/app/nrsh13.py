"""NRSH 13 beyond the BCOM path, for the routes (docs/nrsh_port.md part 2).

:func:`options_from` turns the table's values (``resize_fun``, ``target_res``,
``clip_min``, ``clip_max`` and the run options) into
:class:`~hol2lfd_qt.optics.kernels.nrsh13.RunOptions`; :func:`plan` says which steps a
render takes, whether the fast engine can run it (the binary pre-filter and the on-axis
conversion change the hologram once and commute with its factorisation; absolute clip
levels are post-processing) and, when it cannot, why the reference engine runs;
:func:`render_one` renders one view as NRSH does; :func:`nrsh_run` runs NRSH's usage modes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from hol2lfd_qt.app.checks import check_keys, join
from hol2lfd_qt.errors import ParameterError, PresetError
from hol2lfd_qt.optics.engines.nrsh_run import RunResult, nrsh_run, view_table
from hol2lfd_qt.optics.engines.reference_nrsh13 import prepare_hologram, steps_for
from hol2lfd_qt.optics.fields import FIELDS, NRSH13_FIELDS
from hol2lfd_qt.optics.kernels.nrsh13 import (
    DIRECTIONS,
    USAGE_MODES,
    RunOptions,
    Steps,
    reference_reason,
)
from hol2lfd_qt.optics.kernels.postprocess import write_png

__all__ = [
    "DIRECTIONS",
    "FIELDS",
    "NRSH13_FIELDS",
    "USAGE_MODES",
    "Plan",
    "RunOptions",
    "RunResult",
    "nrsh_run",
    "check_nrsh_table",
    "options_from",
    "plan",
    "render_one",
    "view_table",
    "write_png",
]


def options_from(values: dict, *, family: str = "") -> RunOptions:
    """RunOptions from table values (names of the field table; missing: NRSH's defaults).

    Parameters
    ----------
    values : dict
        ``resize_fun``, ``target_res``, ``clip_min``, ``clip_max``, ``usagemode``,
        ``direction``, ``fps``, ``name_prefix``, ``use_first_frame_reference``.
    family : str
        The dataset (family) tag.

    Returns
    -------
    RunOptions
    """
    v = {k: x for k, x in values.items() if x is not None}
    tr = v.get("target_res")
    kw = {
        "dataset": family or "",
        "resize_fun": v.get("resize_fun"),
        "targetres": tuple(int(x) if float(x).is_integer() else x for x in tr) if tr else None,
    }
    for key in ("clip_min", "clip_max"):
        if key in v:
            x = v[key]
            kw[key] = tuple(float(y) for y in x) if isinstance(x, list | tuple) else (float(x),)
    for key in ("usagemode", "direction", "fps", "name_prefix", "use_first_frame_reference"):
        if key in v:
            kw[key] = v[key]
    return RunOptions(**kw)


@dataclass(frozen=True)
class Plan:
    """How a render runs.

    Attributes
    ----------
    steps : Steps
    reason : str or None
        Why the reference engine must run it (None: any engine).
    hologram : Hologram
        The hologram for the usual route (B1/B2 applied when no reference is needed).
    config : NRSHConfig
        The config with absolute clip levels for the usual route.
    """

    steps: Steps
    reason: str | None
    hologram: object
    config: object


def plan(hologram, config, options: RunOptions, *, engine: str = "auto") -> Plan:
    """The steps of a render and the engine that runs them (errors before any work).

    Parameters
    ----------
    hologram : Hologram
    config : NRSHConfig
    options : RunOptions
    engine : str
        The engine asked for (``fast`` with a step only the reference engine has is an
        error).

    Returns
    -------
    Plan

    Raises
    ------
    ParameterError
        NRSH's validation errors, or ``--engine fast`` for a reference-only step.
    """
    steps = steps_for(hologram, config, options)
    reason = reference_reason(steps)
    if reason is not None and engine == "fast":
        raise ParameterError(
            f"the fast engine does not run this: {reason.removeprefix('the reference engine runs ')}"
            "; use --engine reference (or auto)",
            field="engine",
        )
    holo = hologram
    if reason is None:
        holo = prepare_hologram(hologram, steps)
    lo, hi = options.clip_min, options.clip_max
    if len(lo) == 1 and len(hi) == 1 and lo[0] > -1 and hi[0] > -1:
        config = replace(config, extra={**config.extra, "clip_min": lo, "clip_max": hi})
    return Plan(steps, reason, holo, config)


def render_one(
    hologram,
    config,
    *,
    distance_m: float,
    h: float = 0.0,
    v: float = 0.0,
    aperture=0.0,
    options: RunOptions | None = None,
    float64_phase: bool = False,
):
    """One view as NRSH writes it, on the reference engine: (image, NRSH file name).

    Parameters
    ----------
    hologram : Hologram
    config : NRSHConfig
    distance_m : float
    h, v : float
        Angles (degrees) or pixel positions in [−1, 1].
    aperture : float or (int, int)
    options : RunOptions, optional
    float64_phase : bool

    Returns
    -------
    (uint8 or uint16 ndarray, str)
    """
    res = nrsh_run(
        hologram,
        config,
        distances=[distance_m],
        apertures=[aperture],
        h_pos=[h],
        v_pos=[v],
        options=options,
        out_dir=None,
        float64_phase=float64_phase,
    )
    return res.images[0], res.names[0]


#: Keys of a preset's or job file's ``[nrsh]`` table besides the field table's.
_RUN_KEYS = {
    "usagemode": ("choice", USAGE_MODES),
    "direction": ("choice", DIRECTIONS),
    "fps": ("int", None),
    "name_prefix": ("str", None),
    "use_first_frame_reference": ("bool", None),
    "family": ("str", None),
}


def _run_value(key: str, v, *, path, where: str):
    kind, choices = _RUN_KEYS[key]
    ok = {
        "choice": isinstance(v, str) and choices is not None and v.lower() in choices,
        "int": isinstance(v, int) and not isinstance(v, bool) and v > 0,
        "str": isinstance(v, str) and len(v) <= 200,
        "bool": isinstance(v, bool),
    }[kind]
    if not ok:
        what = {"choice": f"one of {', '.join(choices or ())}", "int": "a positive integer",
                "str": "a word", "bool": "true or false"}[kind]  # fmt: skip
        raise PresetError(f"expected {what}, got {v!r:.60}", path=path, field=where)
    return v.lower() if kind == "choice" else v


def check_nrsh_table(table: dict, *, path=None, where: str = "nrsh") -> dict:
    """A preset's or job file's ``[nrsh]`` table, checked key by key.

    Keys: the field table's ``resize_fun``, ``target_res``, ``clip_min``, ``clip_max``
    (a number or, for a run, a list of numbers) and ``usagemode``, ``direction``, ``fps``,
    ``name_prefix``, ``use_first_frame_reference``, ``family``. The result goes to
    :func:`options_from` (``family`` as its keyword).

    Parameters
    ----------
    table : dict
    path : path, optional
        The document, for the messages.
    where : str
        The dotted name of the table.

    Returns
    -------
    dict
        The checked values.

    Raises
    ------
    PresetError
        An unknown key or a bad value: ``"<path>, field '<where>.<key>': expected …"``.
    """

    fields = {f.name: f for f in NRSH13_FIELDS}
    check_keys(table, set(fields) | set(_RUN_KEYS), path=path, field=where)
    out = {}
    for key, v in table.items():
        at = join(where, key)
        if key in _RUN_KEYS:
            out[key] = _run_value(key, v, path=path, where=at)
        elif key in ("clip_min", "clip_max") and isinstance(v, list):
            out[key] = [fields[key].check(x, where=at, path=path, error=PresetError) for x in v]
        elif key == "resize_fun" and isinstance(v, str):
            out[key] = fields[key].check(v.upper(), where=at, path=path, error=PresetError)
        else:
            out[key] = fields[key].check(v, where=at, path=path, error=PresetError)
    return out


@dataclass(frozen=True)
class SweepPlan:
    """How a sweep runs NRSH 13's steps (:func:`sweep_plan`).

    Attributes
    ----------
    hologram : Hologram
        The hologram for the sweep (B1/B2 applied when no reference is needed; the raw
        hologram for the reference engine, which applies them itself).
    config : NRSHConfig
        The config (absolute clip levels in its ``extra`` when given).
    sweep : SweepParams
        The sweep, with ``engine="reference"`` when the steps need it.
    engine_options : dict
        Keywords for the engine (``steps``, ``options``); empty for the usual route.
    note : str or None
        The line to log: why the reference engine runs, or which steps were applied to
        the hologram; None when no NRSH 13 step applies.
    """

    hologram: object
    config: object
    sweep: object
    engine_options: dict
    note: str | None


def sweep_plan(hologram, config, sweep, values: dict, *, family: str = "", engine=None):
    """NRSH 13's steps for a sweep: the engine that runs them and why (before any work).

    ``engine`` is the engine asked for: None or ``auto`` gives the reference engine when
    :func:`~hol2lfd_qt.optics.kernels.nrsh13.reference_reason` says so (``sweep.engine``
    ``fast`` is then what ``auto`` resolved to), ``fast`` for such a step is one error.

    Parameters
    ----------
    hologram : Hologram
    config : NRSHConfig
    sweep : SweepParams
    values : dict
        The ``[nrsh]`` table's values (:func:`check_nrsh_table`) or the flags'.
    family : str
        The dataset tag (the recipe's, else the hologram's).
    engine : str, optional
        ``auto``, ``fast`` or ``reference`` as asked; None: ``auto``.

    Returns
    -------
    SweepPlan

    Raises
    ------
    ParameterError
        ``--engine fast`` for a reference-only step; a low-resolution mode, lists of
        clip levels or a usage mode other than exhaustive (one view per quilt tile is what
        a sweep is: those are ``nrsh-run``'s); NRSH's validation errors.
    """
    opts = options_from(values, family=family or getattr(hologram, "family", "") or "")
    if opts.usagemode != "exhaustive":
        raise ParameterError(
            f"a sweep renders one view per tile: usagemode {opts.usagemode} is nrsh-run's",
            field="usagemode",
        )
    if len(opts.clip_min) > 1 or len(opts.clip_max) > 1:
        raise ParameterError(
            "a sweep takes one clip level each (lists are nrsh-run's)", field="clip_min"
        )
    pl = plan(hologram, config, opts, engine=engine or "auto")
    if pl.reason is None:
        done = [w for w, on in (("binary pre-filter", pl.steps.binary),
                                ("on-axis conversion", pl.steps.on_axis)) if on]  # fmt: skip
        note = (
            f"NRSH 13: {' and '.join(done)} applied to the hologram (any engine)" if done else None
        )
        return SweepPlan(pl.hologram, pl.config, sweep, {}, note)
    if pl.steps.lowresmode != "disable":
        raise ParameterError(
            f"a sweep keeps the hologram's resolution: resize_fun {opts.resize_fun} changes each "
            "view's aperture (use render or nrsh-run)",
            field="resize_fun",
        )
    if sweep.engine != "reference":
        sweep = replace(sweep, engine="reference")
    kw = {"steps": pl.steps, "options": opts}
    return SweepPlan(hologram, pl.config, sweep, kw, f"engine: reference ({pl.reason})")
