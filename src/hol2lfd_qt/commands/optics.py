"""CLI commands of the NRSH port: ``render`` (one view) and ``sweep`` (all views).

Input is an EXR pair with an NRSH config (``--real --imag --config``) or a preset
(``--preset NAME|FILE``, whose values the flags override). Heavy imports happen inside
the command functions.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def _aperture(text: str):
    """``6`` (degrees) or NRSH's pixel mode ``2048x2048``."""
    t = text.strip().lower().strip("[]")
    if "x" in t:
        try:
            a, b = (int(s) for s in t.split("x"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected DEG or HxW pixels, got {text!r}") from None
        return (a, b)
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected DEG or HxW pixels, got {text!r}") from None


def _common(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("input (an EXR pair with its NRSH config, or a preset)")
    g.add_argument("--real", type=Path, help="real-part EXR")
    g.add_argument("--imag", type=Path, help="imaginary-part EXR")
    g.add_argument("--config", type=Path, help="NRSH config (.txt)")
    g.add_argument("--preset", help="preset name or .toml file (flags override its values)")
    g.add_argument("--data-dir", type=Path, help="folder holding the preset's EXR pair")
    p.add_argument("--distance", type=float, metavar="M", help="reconstruction distance z (m)")
    p.add_argument(
        "--aperture",
        type=_aperture,
        metavar="DEG",
        help="aperture half-angle in degrees (0 = whole hologram) or HxW pixels "
        "(default: the preset's, else 0 for render and 6 for sweep)",
    )
    p.add_argument(
        "--engine",
        choices=["auto", "reference", "fast"],
        help="default: the preset's, else auto = fast (reference for "
        "nrsh-orthographic and pixel-mode apertures)",
    )
    p.add_argument(
        "--view",
        choices=["perspective", "orthographic", "nrsh-orthographic"],
        help="view model (default perspective)",
    )
    p.add_argument(
        "--float64-phase",
        action="store_true",
        help="ASM phase in float64 instead of NRSH's float32",
    )
    p.add_argument(
        "--npy", action="store_true", help="also save the float image before quantisation (.npy)"
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="reconstruct one view (NRSH semantics) to a PNG")
    _common(p)
    p.add_argument("--h-angle", type=float, metavar="DEG", help="horizontal angle (default 0)")
    p.add_argument("--v-angle", type=float, metavar="DEG", help="vertical angle (default 0)")
    p.add_argument(
        "-o", "--out", type=Path, help="output PNG, or a folder for the NRSH-named PNG (default: .)"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the output PNG (and .npy) if it exists (default: refused before rendering)",
    )
    p.set_defaults(func=cmd_render)

    p = sub.add_parser(
        "sweep", help="render the views of an angle sweep (NRSH-named PNGs + views.json)"
    )
    _common(p)
    p.add_argument(
        "--h-range",
        type=float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="horizontal angle range in degrees",
    )
    p.add_argument(
        "--v-range",
        type=float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="vertical angle range in degrees",
    )
    p.add_argument("--cols", type=int, metavar="N_h", help="quilt columns")
    p.add_argument("--rows", type=int, metavar="N_v", help="quilt rows")
    p.add_argument(
        "--grid",
        action="store_true",
        help="2D grid: θ over columns, φ over rows (default: one sweep)",
    )
    p.add_argument(
        "--skip-out-of-bounds",
        action="store_true",
        help="skip views whose aperture leaves the hologram instead of failing",
    )
    quilt = p.add_mutually_exclusive_group()
    quilt.add_argument(
        "--quilt",
        action="store_true",
        help="also write the quilt (<name>_qs<cols>x<rows>a<aspect>.png, the recipe's "
        "layout; skipped views black) into the output folder",
    )
    quilt.add_argument(
        "--quilt-only",
        action="store_true",
        help="write only the quilt: the views go straight into its tiles in memory, no "
        "full-size view files",
    )
    p.add_argument(
        "--device",
        metavar="MODEL",
        help="a Looking Glass model (go, portrait, ...; see 'hol2lfd devices --models'): "
        "its default quilt, and its view count and view cone unless --cols/--rows/--h-range",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an output folder holding files this program did not make (they "
        "are kept unless a new file has the same name)",
    )
    _file_flags(p)
    p.add_argument("-o", "--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=cmd_sweep)
    register_focus(sub)


def _file_flags(p: argparse.ArgumentParser) -> None:
    """The sweep's flags on how its files are written and timed."""
    p.add_argument(
        "--png-compression",
        choices=("auto", "fast", "none", "small"),
        help="deflate the view PNGs: auto (default: only where it pays; speckled views are "
        "stored), fast, none (no deflate: the least CPU, the largest files) or small; all "
        "are standard 16-bit PNGs",
    )
    p.add_argument(
        "--timings",
        action="store_true",
        help="print where the time went on stderr (reading, the first view with the "
        "preparation, the cost per further view, the files after the last view)",
    )


#: Recipe fields and the flags that set them (errors name the flag).
_FLAGS = {
    "sweep.distance_m": "--distance",
    "sweep.aperture_deg": "--aperture",
    "sweep.h_range_deg": "--h-range",
    "sweep.v_range_deg": "--v-range",
    "sweep.cols": "--cols",
    "sweep.rows": "--rows",
    "sweep.view": "--view",
    "sweep.engine": "--engine",
    "preset": "--preset",
    "device": "--device",
    "real": "--real",
    "imag": "--imag",
}


def _input_table(args) -> dict:
    """The recipe table of the input flags (a preset, or an EXR pair with its config)."""
    from hol2lfd_qt.errors import ParameterError

    table: dict = {}
    if args.preset:
        if args.real or args.imag:
            raise ParameterError("give either --preset or --real/--imag, not both", field="preset")
        table["preset"] = str(args.preset)
    else:
        missing = [f"--{n}" for n in ("real", "imag", "config") if getattr(args, n) is None]
        if missing:
            raise ParameterError(
                f"missing {', '.join(missing)} (or give --preset)", field=missing[0].lstrip("-")
            )
        table["real"], table["imag"] = str(args.real), str(args.imag)
    if args.config:
        table["config"] = {"file": str(args.config)}
    return table


def _sweep_table(args, *, single: bool, has_base: bool) -> dict:
    """The sweep overrides given as flags."""
    from hol2lfd_qt.errors import ParameterError

    d: dict = {}
    if args.distance is not None:
        d["distance_m"] = args.distance
    if isinstance(args.aperture, float):
        d["aperture_deg"] = args.aperture
    elif args.aperture is None and not has_base and single:
        d["aperture_deg"] = 0.0  # render: the whole hologram; sweep: SweepParams' 6 degrees
    elif args.aperture is not None and not single:
        raise ParameterError(
            "pixel-mode apertures are for single views (render); the sweep "
            "takes an angle in degrees",
            field="aperture",
        )
    for flag in ("engine", "view"):
        if getattr(args, flag) is not None:
            d[flag] = getattr(args, flag)
    if args.float64_phase:
        d["float64_phase"] = True
    if single:
        return d
    for flag, key in (("h_range", "h_range_deg"), ("v_range", "v_range_deg")):
        if getattr(args, flag) is not None:
            d[key] = list(getattr(args, flag))
    for key in ("cols", "rows"):
        if getattr(args, key) is not None:
            d[key] = getattr(args, key)
    if args.grid:
        d["grid"] = True
    if args.skip_out_of_bounds:
        d["skip_out_of_bounds"] = True
    return d


def recipe_from_args(args, *, single: bool = False):
    """The :class:`~hol2lfd_qt.app.recipe.Recipe` the ``render``/``sweep`` flags describe
    (through the one recipe parser; errors name the flag)."""
    from dataclasses import replace

    from hol2lfd_qt.app.parse import recipe_from_dict
    from hol2lfd_qt.errors import ParameterError, PresetError

    table = _input_table(args)
    table["sweep"] = _sweep_table(args, single=single, has_base="preset" in table)
    if getattr(args, "device", None):
        table["device"] = args.device
    try:
        recipe = recipe_from_dict(table, base_dir=Path.cwd(), data_dir=args.data_dir)
    except PresetError as err:
        flag = _FLAGS.get(err.field or "")
        if flag is None:
            raise
        raise err.relabel(ParameterError, field=flag) from err
    if "real" in table:  # explicit files: the hologram is named after its config
        recipe = recipe.replace(hologram_name=recipe.config.name)
    if getattr(args, "npy", False):
        recipe = recipe.replace(output=replace(recipe.output, npy=True))
    if getattr(args, "png_compression", None):
        recipe = recipe.replace(output=replace(recipe.output, png_compression=args.png_compression))
    return recipe


def _render_target(args, config, h, v, a, distance_m) -> Path:
    """The PNG ``render`` writes; an existing one (or its .npy) is refused before the work
    unless ``--overwrite``."""
    from hol2lfd_qt.errors import ParameterError
    from hol2lfd_qt.io.naming import nrsh_name

    out = args.out if args.out is not None else Path(".")
    if out.suffix.lower() != ".png":
        prefix = str(config.extra.get("name_prefix", "") or "")
        stem = nrsh_name(
            config.name,
            h_angle_deg=h,
            v_angle_deg=v,
            aperture=a,
            distance_m=distance_m,
            prefix=prefix,
        )
        out = out / f"{stem}.png"
    targets = [out, out.with_suffix(".npy")] if args.npy else [out]
    for t in targets:
        if (t.exists() or t.is_symlink()) and not (args.overwrite and t.is_file()):
            why = "use --overwrite to replace it" if t.is_file() else "not a regular file"
            raise ParameterError(f"{t}: exists; {why}", field="--out")
    return out


def cmd_render(args) -> int:
    from hol2lfd_qt.app.pipeline import load_hologram
    from hol2lfd_qt.optics.params import resolve_engine
    from hol2lfd_qt.optics.sweep import render_view, write_view
    from hol2lfd_qt.progress import TerminalBar

    recipe = recipe_from_args(args, single=True)
    config, sw = recipe.config, recipe.sweep
    h = args.h_angle if args.h_angle is not None else 0.0
    v = args.v_angle if args.v_angle is not None else 0.0
    a = args.aperture if isinstance(args.aperture, tuple) else sw.aperture_deg
    engine = args.engine or (sw.engine if args.preset else "auto")
    out = _render_target(args, config, h, v, a, sw.distance_m)
    holo = load_hologram(recipe)
    view = render_view(
        holo,
        config,
        distance_m=sw.distance_m,
        h_angle_deg=h,
        v_angle_deg=v,
        aperture_deg=a,
        view=sw.view,
        engine=resolve_engine(engine, sw.view, a),
        float64_phase=sw.float64_phase,
        on_progress=TerminalBar("render"),
    )
    write_view(view, config, out, npy=args.npy)
    print(out)
    return 0


class SweepClock:
    """Times a recipe run from its events: reading, the first view (with the engine's
    preparation), the further views, what follows the last view (files, quilt)."""

    def __init__(self):
        self.start = time.perf_counter()
        self.loaded = None
        self.first = None
        self.last = None
        self.views = 0

    def __call__(self, ev) -> None:
        """Note the time of ``ev`` (a Progress event of :func:`run_recipe`)."""
        now = time.perf_counter()
        if ev.stage == "load" and ev.done == ev.total:
            self.loaded = now
        if ev.stage == "views" and ev.payload is not None:
            self.views = ev.done
            self.first = now if self.first is None else self.first
            self.last = now

    def summary(self) -> str:
        """One line: the times, and the cost per view after the first."""
        end = time.perf_counter()
        loaded = self.loaded or self.start
        first = self.first or end
        parts = [f"reading {loaded - self.start:.2f} s", f"first view {first - loaded:.2f} s"]
        if self.views > 1:
            more = end - first
            parts.append(
                f"{self.views - 1} more views and the files {more:.2f} s "
                f"({more / (self.views - 1):.4f} s per view)"
            )
        parts.append(f"after the last view {end - (self.last or end):.2f} s")
        return "timings: " + ", ".join(parts) + f", total {end - self.start:.2f} s"


def cmd_sweep(args) -> int:
    from hol2lfd_qt.app.outputs import files_under, owned_files
    from hol2lfd_qt.app.pipeline import run_recipe_staged
    from hol2lfd_qt.errors import Cancelled
    from hol2lfd_qt.progress import TerminalBar, drive

    recipe = recipe_from_args(args)
    signals = getattr(args, "cancel", None)  # the CLI's SIGINT/SIGTERM token
    if signals is not None:
        signals.cooperative = True
    previous = files_under(args.out) & owned_files(args.out)
    bar, views, clock = TerminalBar("sweep"), [0], SweepClock()

    def on_event(ev) -> None:
        if ev.stage == "views" and ev.payload is not None:
            views[0] = ev.done
        clock(ev)
        bar(ev)

    gen = run_recipe_staged(
        recipe,
        args.out,
        overwrite=args.overwrite,
        write_views=not args.quilt_only,
        write_quilt=args.quilt or args.quilt_only,
        data_dir=args.data_dir,
        cancel=signals.token if signals is not None else None,
    )
    try:
        result = drive(gen, on_event)
    except Cancelled:
        print(
            f"sweep: {views[0]} of {recipe.n_views} views computed; nothing written, "
            f"{args.out} left as it was",
            file=sys.stderr,
        )
        raise
    if args.timings:
        print(clock.summary(), file=sys.stderr)
    if previous:
        print(f"replaced the {len(previous)} file(s) of the previous run", file=sys.stderr)
    if result.sweep.skipped:
        print(
            f"skipped {len(result.sweep.skipped)} out-of-bounds view(s): "
            f"{', '.join(map(str, result.sweep.skipped))}",
            file=sys.stderr,
        )
    if "views" in result.files:
        print(result.files["views"])
    if "quilt" in result.files:
        print(result.files["quilt"])
    return 0


# -- focus (fast-engine autofocus) --------------------------------------------------------


def register_focus(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "focus", help="find the reconstruction distance of best focus (autofocus over a z range)"
    )
    p.add_argument("real", type=Path, help="real-part EXR")
    p.add_argument("imag", type=Path, help="imaginary-part EXR")
    p.add_argument("--config", type=Path, required=True, help="NRSH config (.txt)")
    p.add_argument(
        "--z-range",
        type=float,
        nargs=2,
        required=True,
        metavar=("MIN", "MAX"),
        help="search range in metres",
    )
    p.add_argument(
        "--h-angle",
        type=float,
        default=0.0,
        metavar="DEG",
        help="direction of the band used (default 0)",
    )
    p.add_argument(
        "--aperture",
        type=float,
        default=0.0,
        metavar="DEG",
        help="half-angle of the band (default 0: the whole hologram)",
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
    from hol2lfd_qt.errors import ParameterError
    from hol2lfd_qt.io.exr import read_pair
    from hol2lfd_qt.io.nrsh_config import load_config
    from hol2lfd_qt.optics.focus import autofocus, plot_focus
    from hol2lfd_qt.progress import TerminalBar, drive

    if args.out is not None and args.out.suffix.lower() != ".png":
        raise ParameterError(f"the plot is a PNG file, got {args.out}", field="out")
    config = load_config(args.config)
    holo = read_pair(
        args.real, args.imag, pitch=config.pixel_pitch, wavelengths=config.wlen, name=config.name
    )
    res = drive(
        autofocus(
            holo,
            config,
            z_range_m=tuple(args.z_range),
            h_angle_deg=args.h_angle,
            aperture_deg=args.aperture,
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
