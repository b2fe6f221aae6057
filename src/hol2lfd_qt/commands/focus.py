"""CLI command ``focus``: the reconstruction distance of best focus (fast-engine autofocus
over a z range), through :func:`hol2lfd_qt.app.focus.find_focus`.

Input as ``render``/``sweep``: ``--real/--imag --config`` or ``--preset`` (the pair as two
positional paths is the old spelling, still read).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hol2lfd_qt.app.fields import add_flag
from hol2lfd_qt.app.focus import find_focus, plot_focus
from hol2lfd_qt.app.pipeline import load_hologram
from hol2lfd_qt.app.views import AngleAperture, ViewAngles
from hol2lfd_qt.commands.inputs import add_input_flags, recipe_from_args
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.progress import TerminalBar, drive


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "focus", help="find the reconstruction distance of best focus (autofocus over a z range)"
    )
    add_input_flags(p, positional=True)
    p.add_argument(
        "--z-range",
        type=float,
        nargs=2,
        required=True,
        metavar=("MIN", "MAX"),
        help="search range in metres",
    )
    add_flag(p, "h_angle_deg", help="direction of the band used, degrees (default 0)")
    add_flag(
        p,
        "aperture_deg",
        dest="aperture",
        help_extra="the half-angle of the band; default 0: the whole hologram",
    )
    p.add_argument(
        "--metric", default="tenengrad", choices=["tenengrad", "variance", "concentration"]
    )
    p.add_argument(
        "--roi",
        type=float,
        nargs=4,
        metavar=("X0", "Y0", "X1", "Y1"),
        help="region the metric looks at, fractions of width/height (y down)",
    )
    p.add_argument("-o", "--out", type=Path, help="write a plot of the metric (PNG)")
    p.set_defaults(func=cmd_focus)


def cmd_focus(args) -> int:
    if args.out is not None and args.out.suffix.lower() != ".png":
        raise ParameterError(f"the plot is a PNG file, got {args.out}", field="out")
    at = ViewAngles(args.h_angle_deg or 0.0)
    aperture = AngleAperture(args.aperture or 0.0)
    z0, z1 = args.z_range
    recipe = recipe_from_args(args, {"distance_m": (z0 + z1) / 2})
    holo = load_hologram(recipe)
    res = drive(
        find_focus(
            recipe,
            holo,
            z_range_m=(z0, z1),
            at=at,
            aperture=aperture,
            metric=args.metric,
            roi=tuple(args.roi) if args.roi else None,
        ),
        TerminalBar("focus"),
    )
    if args.out is not None:
        plot_focus(res, args.out, title=f"{holo.name}: {args.metric}")
    print(
        f"best distance: {res.best_m:.6g} m (depth of focus {res.depth_of_focus_m:.3g} m, "
        f"{len(res.distances_m)} distances)"
    )
    return 0
