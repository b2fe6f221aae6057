"""``render``'s NRSH 13 options beyond the BCOM path (docs/nrsh_port.md part 2):
``--resize-fun DR``, ``--target-res R C``, ``--clip-min X --clip-max Y``, from the field
table (:data:`~hol2lfd_qt.optics.fields.NRSH13_FIELDS`). The dataset tag is the hologram's
family (``--family`` or the file's). Steps only the reference engine has run there, and the
log says why; the others go the usual route."""

from __future__ import annotations

import sys
from pathlib import Path


def add_render_flags(p) -> None:
    """Register the NRSH 13 flags on the ``render`` parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
    """
    from hol2lfd_qt.app.fields import add_flag
    from hol2lfd_qt.optics.fields import NRSH13_FIELDS

    g = p.add_argument_group("NRSH 13 (low resolution, absolute clip levels)")
    for f in NRSH13_FIELDS:
        if f.name == "resize_fun":
            add_flag(g, f.name, type=str.upper)
        else:
            add_flag(g, f.name)


def _values(args) -> dict:
    from hol2lfd_qt.app.fields import flag_values
    from hol2lfd_qt.errors import ParameterError
    from hol2lfd_qt.optics.fields import NRSH13_FIELDS

    v = flag_values(args, NRSH13_FIELDS)
    if ("clip_min" in v) != ("clip_max" in v):
        raise ParameterError("give --clip-min and --clip-max together", field="--clip-min")
    return v


def render(args, config, holo, *, distance_m, h, v, aperture, engine, float64_phase):
    """Render through NRSH 13's steps when a flag or the family needs them.

    Parameters
    ----------
    args : argparse.Namespace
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
    from hol2lfd_qt.app import nrsh13
    from hol2lfd_qt.optics.kernels.postprocess import write_png

    family = getattr(args, "family", None) or getattr(holo, "family", "") or ""
    opts = nrsh13.options_from(_values(args), family=family)
    pl = nrsh13.plan(holo, config, opts, engine=engine)
    if pl.reason is None:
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
    write_png(out, image)
    print(out)
    return 0, holo, config
