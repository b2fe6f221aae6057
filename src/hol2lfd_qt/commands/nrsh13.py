"""``render``'s NRSH 13 options beyond the BCOM path (docs/nrsh_port.md part 2):
``--resize-fun DR``, ``--target-res R C``, ``--clip-min X --clip-max Y``, from the field
table (:data:`~hol2lfd_qt.optics.fields.NRSH13_FIELDS`). The dataset tag is the hologram's
family (``--family`` or the file's). Steps only the reference engine has run there, and the
log says why; the others go the usual route."""

from __future__ import annotations

import sys
from pathlib import Path

from hol2lfd_qt.app import fields, nrsh13
from hol2lfd_qt.app.fields import add_flag
from hol2lfd_qt.app.nrsh13 import DIRECTIONS, FIELDS, NRSH13_FIELDS, USAGE_MODES
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.nrsh_config import load_config
from hol2lfd_qt.io.source import open_source


def _aperture(text: str):
    """``6`` (degrees) or NRSH's pixel mode ``2048x2048``."""
    import argparse

    t = text.strip().lower().strip("[]")
    try:
        if "x" in t:
            a, b = (int(x) for x in t.split("x"))
            return (a, b)
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected DEG or RxC pixels, got {text!r}") from None


def add_render_flags(p) -> None:
    """Register the NRSH 13 flags on the ``render`` parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """

    g = p.add_argument_group("NRSH 13 (low resolution, absolute clip levels)")
    for f in NRSH13_FIELDS:
        if f.name == "resize_fun":
            add_flag(g, f.name, type=str.upper)
        else:
            add_flag(g, f.name)


#: How the lines the NRSH 13 steps log begin (render prints them; sweep's "load" events).
NOTES = ("engine: reference (", "NRSH 13: ")


def flag_values(args) -> dict:
    """The NRSH 13 flags given (field names; ``--clip-min`` needs ``--clip-max``).

    Parameters
    ----------
    args : argparse.Namespace

    Returns
    -------
    dict
    """
    return _values(args)


def _values(args) -> dict:
    v = fields.flag_values(args, NRSH13_FIELDS)
    if ("clip_min" in v) != ("clip_max" in v):
        raise ParameterError("give --clip-min and --clip-max together", field="--clip-min")
    return v


def render(args, recipe, holo, at, aperture, engine):
    """``render``'s hook: NRSH 13's steps when a flag or the family needs them.

    Parameters
    ----------
    args : argparse.Namespace
    recipe : Recipe
    holo : Hologram
    at : ViewAngles or PixelPosition
    aperture : AngleAperture or PixelAperture
    engine : str

    Returns
    -------
    (int or None, Hologram, Recipe)
        The exit code when the view was written here (reference-only steps), else None
        with the hologram and recipe for the usual route.
    """
    h, v = at.engine_value
    done, holo, config = render_view(
        args, recipe.config, holo, distance_m=recipe.sweep.distance_m, h=h, v=v,
        aperture=aperture.engine_value, engine=engine,
        float64_phase=recipe.sweep.float64_phase,
    )  # fmt: skip
    if config is not recipe.config:
        recipe = recipe.replace(config=config)
    return done, holo, recipe


def render_view(args, config, holo, *, distance_m, h, v, aperture, engine, float64_phase):
    """Render through NRSH 13's steps when a flag or the family needs them.

    Parameters
    ----------
    args : argparse.Namespace
        ``out``, ``family`` and the NRSH 13 flags.
    config : NRSHConfig
    holo : Hologram
    distance_m, h, v : float
    aperture : float or (int, int)
    engine : str
    float64_phase : bool

    Returns
    -------
    (int or None, Hologram, NRSHConfig)
        The exit code when the view was written here (reference-only steps), else None
        with the hologram and config for the usual route.
    """

    family = getattr(args, "family", None) or getattr(holo, "family", "") or ""
    opts = nrsh13.options_from(_values(args), family=family)
    pl = nrsh13.plan(holo, config, opts, engine=engine)
    if pl.reason is None:
        done = [w for w, on in (("binary pre-filter", pl.steps.binary),
                                ("on-axis conversion", pl.steps.on_axis)) if on]  # fmt: skip
        if done:
            print(f"NRSH 13: {' and '.join(done)} applied to the hologram (any engine)",
                  file=sys.stderr)  # fmt: skip
        return None, pl.hologram, pl.config
    print(f"engine: reference ({pl.reason})", file=sys.stderr)
    image, name = nrsh13.render_one(
        holo,
        config,
        distance_m=distance_m,
        h=h,
        v=v,
        aperture=aperture,
        options=opts,
        float64_phase=float64_phase,
    )
    out = args.out if args.out is not None else Path(".")
    if out.suffix.lower() != ".png":
        out = out / name
    nrsh13.write_png(out, image)
    print(out)
    return 0, holo, config


def register(sub) -> None:
    """``hol2lfd nrsh-run``: one NRSH 13 run with lists (usage modes).

    Parameters
    ----------
    sub : argparse._SubParsersAction
    """

    p = sub.add_parser(
        "nrsh-run",
        help="an NRSH 13 run over lists of distances, apertures and positions "
        "(usage modes exhaustive, individual, dynamic = mp4, complex = the field as .mat)",
    )
    g = p.add_argument_group("input (a hologram file with its NRSH config)")
    g.add_argument("--hologram", type=Path, required=True,
                   help="hologram file (EXR pair half, .mat, .npy, BMP) or folder")  # fmt: skip
    g.add_argument("--imag", type=Path, help="the second file of a pair (default: found)")
    g.add_argument("--variable", help="the array of a .mat/.npz file")
    g.add_argument("--config", type=Path, required=True, help="NRSH config (.txt)")
    g.add_argument("--family", help="dataset tag (NRSH's dataset: wut_disp, emergimg, …)")
    p.add_argument("--distance", type=float, nargs="+", required=True, metavar="Z",
                   help="reconstruction distances (m)")  # fmt: skip
    p.add_argument("--aperture", type=_aperture, nargs="+", default=[0.0], metavar="A",
                   help="apertures: degrees or RxC pixels (default 0)")  # fmt: skip
    p.add_argument("--h-pos", type=float, nargs="+", default=[0.0], metavar="H",
                   help="horizontal angles (degrees) or pixel positions in [-1, 1]")  # fmt: skip
    p.add_argument("--v-pos", type=float, nargs="+", default=[0.0], metavar="V",
                   help="vertical angles (degrees) or pixel positions in [-1, 1]")  # fmt: skip
    p.add_argument("--usage-mode", choices=USAGE_MODES, default="exhaustive",
                   help="NRSH's usagemode (default exhaustive)")  # fmt: skip
    p.add_argument("--direction", choices=DIRECTIONS, default="forward",
                   help="complex mode: forward or inverse propagation")  # fmt: skip
    p.add_argument("--fps", type=int, default=10, help="dynamic mode: frames per second")
    p.add_argument("--name-prefix", default="", help="prefix of every output name")
    p.add_argument("--no-first-frame-reference", action="store_true",
                   help="use the given clip lists per view (NRSH: use_first_frame_reference 0)")  # fmt: skip
    p.add_argument("--clip-min", type=float, nargs="+", metavar="X", help="clip_min per view")
    p.add_argument("--clip-max", type=float, nargs="+", metavar="Y", help="clip_max per view")
    add_flag(p, "resize_fun", type=str.upper)
    add_flag(p, "target_res")
    p.add_argument("--engine", choices=["auto", "reference"], default="auto",
                   help="NRSH runs use the reference engine")  # fmt: skip
    p.add_argument("-o", "--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=cmd_nrsh_run)


def cmd_nrsh_run(args) -> int:
    """Run ``hol2lfd nrsh-run``.

    Parameters
    ----------
    args : argparse.Namespace

    Returns
    -------
    int
        0.
    """
    from dataclasses import replace

    config = load_config(args.config)
    values = fields.flag_values(
        args, [f for f in NRSH13_FIELDS if f.name in ("resize_fun", "target_res")]
    )
    for key in ("clip_min", "clip_max"):
        given = getattr(args, key)
        if given is not None:
            values[key] = [FIELDS[key].check(x, where=f"--{key.replace('_', '-')}") for x in given]
    values.update(usagemode=args.usage_mode, direction=args.direction, fps=args.fps,
                  name_prefix=args.name_prefix,
                  use_first_frame_reference=not args.no_first_frame_reference)  # fmt: skip
    src = open_source(args.hologram, args.imag, variable=args.variable, family=args.family)
    holo = src.load(config, name=config.name)
    opts = nrsh13.options_from(values, family=args.family or holo.family)
    if args.usage_mode == "complex":
        config = replace(config, save_as_mat=True)  # the field is this mode's only output
    res = nrsh13.nrsh_run(holo, config, distances=args.distance, apertures=args.aperture,
                          h_pos=args.h_pos, v_pos=args.v_pos, options=opts,
                          out_dir=args.out)  # fmt: skip
    for p in res.paths:
        print(p)
    return 0
