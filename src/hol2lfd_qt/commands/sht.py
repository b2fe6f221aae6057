"""CLI: ``hol2lfd sht field`` and ``hol2lfd sht views`` (spherical holograms, docs/sht.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hol2lfd_qt.app.fields import FIELDS
from hol2lfd_qt.app.sht import (
    SHTSpec,
    default_view_pixels,
    direct_field,
    load_points_csv,
    save_field_maps,
    save_field_npz,
    sht_field,
    sht_layout,
    sht_plan,
    sht_quilt,
    sht_views,
    write_sht_views,
)
from hol2lfd_qt.app.views import AngleAperture
from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.progress import TerminalBar, drive


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "points",
        type=Path,
        metavar="POINTS.csv",
        help="point cloud: x,y,z,amplitude or x,y,z,amplitude_re,amplitude_im (m)",
    )
    p.add_argument(
        "--wavelength", type=float, required=True, metavar="M", help="wavelength in metres"
    )
    p.add_argument(
        "--radius",
        type=float,
        required=True,
        metavar="M",
        help="radius of the observation sphere in metres (> object radius)",
    )
    p.add_argument(
        "--lmax",
        type=int,
        default=None,
        metavar="L",
        help="expansion degree (default: band-limit rule, raised near the object)",
    )
    p.add_argument(
        "--kernel",
        choices=["exact", "sando"],
        default="exact",
        help="exact spherical-Hankel kernel (default) or Sando's hemisphere kernel",
    )
    p.add_argument(
        "--backend",
        choices=["ducc0", "pyshtools", "pyshtools-fortran"],
        default=None,
        help="SH transform backend (default ducc0)",
    )


def register(sub: argparse._SubParsersAction) -> None:
    grp = sub.add_parser("sht", help="spherical holograms by spherical-harmonic transform")
    ssub = grp.add_subparsers(dest="sht_command", metavar="SUBCOMMAND")
    grp.set_defaults(func=lambda args: (grp.print_help(), 0)[1])

    p = ssub.add_parser(
        "field", help="field of a point cloud on a sphere -> npz (theta, phi, field)"
    )
    _common(p)
    p.add_argument("-o", "--out", type=Path, required=True, metavar="field.npz")
    p.add_argument(
        "--maps",
        type=Path,
        default=None,
        metavar="PREFIX",
        help="also write PREFIX_amplitude.png and PREFIX_phase.png (equirectangular)",
    )
    p.add_argument(
        "--verify",
        type=int,
        default=0,
        metavar="N",
        help="compare N random grid points with direct summation and print the relative L2 error",
    )
    p.set_defaults(func=cmd_field)
    _register_views(ssub)


def _register_views(ssub) -> None:
    p = ssub.add_parser(
        "views", help="views of a point cloud decoded from its spherical hologram (and a quilt)"
    )
    _common(p)
    p.add_argument(
        "--h-range",
        type=float,
        nargs=2,
        required=True,
        metavar=("MIN", "MAX"),
        help="horizontal view angles in degrees (view 0 at MIN)",
    )
    p.add_argument("--cols", type=int, required=True, metavar="N")
    p.add_argument("--rows", type=int, required=True, metavar="M")
    p.add_argument(
        "--aperture",
        type=float,
        required=True,
        metavar="DEG",
        help="half-angle of the synthetic aperture on the sphere, degrees",
    )
    p.add_argument(
        "--fov",
        type=float,
        default=None,
        metavar="M",
        help="image side in metres (default 2.2 × object radius)",
    )
    p.add_argument(
        "--pixels",
        type=int,
        default=None,
        metavar="N",
        help="image side in pixels (default: at least 256 and 2x the aperture samples)",
    )
    p.add_argument(
        "--focus-depth",
        "--focus",
        dest="focus_depth",
        type=float,
        default=0.0,
        metavar="M",
        help="depth of the plane in focus along each view direction (m); --focus is the "
        "old spelling",
    )
    p.add_argument("--quilt", action="store_true", help="also assemble and save a quilt")
    p.add_argument(
        "--quilt-size",
        type=int,
        nargs=2,
        default=None,
        metavar=("W", "H"),
        help="quilt size in pixels (default: the layout rule: 420x560 tiles, or --device's)",
    )
    p.add_argument(
        "--device",
        metavar="MODEL",
        help="a Looking Glass model (go, portrait, ...): the quilt follows its default "
        "quilt, as the sweep's does",
    )
    p.add_argument("-o", "--out", type=Path, required=True, metavar="DIR")
    p.set_defaults(func=cmd_views)


def _compute(args):
    spec = SHTSpec(
        wavelength_m=args.wavelength,
        radius_m=args.radius,
        lmax=args.lmax,
        kernel=args.kernel,
        backend=args.backend,
    )
    pc = load_points_csv(args.points)
    pl, warned = sht_plan(spec, pc)
    print(f"{args.points.name}: {pc.n} points; {pl.describe()}", file=sys.stderr)
    for w in warned:
        print(f"hol2lfd sht: warning: {w}", file=sys.stderr)
    sph = drive(sht_field(spec, pc), TerminalBar("sht field"))
    return pc, pl, sph


def cmd_field(args) -> int:
    import numpy as np

    if args.out.suffix != ".npz":
        raise SHTError(f"{args.out}: the output must be an .npz file")
    pc, _, sph = _compute(args)
    save_field_npz(sph, args.out)
    written = [args.out]
    if args.maps is not None:
        written += list(save_field_maps(sph, args.maps))
    if args.verify > 0:
        rng = np.random.default_rng(0)
        pts = sph.points().reshape(-1, 3)
        idx = rng.choice(pts.shape[0], size=min(args.verify, pts.shape[0]), replace=False)
        ref = direct_field(pc, pts[idx], wavelength_m=sph.wavelength_m)
        err = np.linalg.norm(sph.field.reshape(-1)[idx] - ref) / np.linalg.norm(ref)
        print(f"relative L2 error vs direct summation at {idx.size} points: {err:.2e}")
    t = sph.timings
    print(f"lmax {sph.lmax}: spectrum {t['spectrum']:.3f} s, SHT {t['sht']:.3f} s")
    for w in written:
        print(w)
    return 0


def cmd_views(args) -> int:
    import numpy as np

    if args.cols < 1 or args.rows < 1:
        raise SHTError(f"--cols/--rows: must be >= 1, got {args.cols} x {args.rows}")
    if not 0 < args.aperture < FIELDS["aperture_deg"].hi:  # ψ of the table, and not 0
        raise SHTError(
            f"--aperture: must be in (0, {FIELDS['aperture_deg'].hi:g}) degrees, "
            f"got {args.aperture}"
        )
    aperture = AngleAperture(args.aperture)
    # check the quilt before any work
    layout = None
    if args.quilt:
        layout = sht_layout(args.cols, args.rows, size=args.quilt_size, device=args.device)
    pc, pl, sph = _compute(args)
    n = args.cols * args.rows
    angles = np.linspace(args.h_range[0], args.h_range[1], n)
    fov = args.fov or 2.2 * pl.object_radius_m
    pixels = args.pixels or default_view_pixels(
        aperture_deg=args.aperture, fov_m=fov, wavelength_m=sph.wavelength_m
    )
    views = drive(
        sht_views(
            sph,
            h_angles_deg=angles,
            aperture=aperture,
            fov_m=fov,
            n_pixels=pixels,
            focus_depth_m=args.focus_depth,
        ),
        TerminalBar("sht views"),
    )
    out = args.out
    stem = args.points.stem
    write_sht_views(views, angles, out, stem)
    print(
        f"{n} views ({pixels}x{pixels}, fov {fov * 1e6:.3g} um, aperture "
        f"{args.aperture:g} deg) in {out}"
    )
    if layout is not None:
        meta = {
            "source": str(args.points),
            "method": "sht",
            "kernel": sph.kernel,
            "lmax": sph.lmax,
            "wavelength_m": sph.wavelength_m,
            "radius_m": sph.radius_m,
            "h_angles_deg": [float(a) for a in angles],
            "aperture_deg": args.aperture,
            "fov_m": fov,
        }
        print(sht_quilt(views, layout, out, stem, meta))
    return 0
