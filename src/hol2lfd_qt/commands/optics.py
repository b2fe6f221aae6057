"""CLI commands of the NRSH port: ``render`` (one view) and ``sweep`` (all views).

Input is an EXR pair with an NRSH config (``--real --imag --config``) or a preset
(``--preset NAME|FILE``, whose values the flags override); the flags come from the
parameter table (:mod:`hol2lfd_qt.app.fields`) and everything runs through the
application layer (:mod:`hol2lfd_qt.app`). ``render`` places a view by angles
(``--h-angle/--v-angle``, θ and φ in degrees) or, with a pixel aperture
(``--aperture RxC``), by NRSH's window position (``--h-pos/--v-pos`` in [−1, 1]; the old
spelling ``--h-angle/--v-angle`` for positions is still read).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from hol2lfd_qt.app.fields import FIELDS, SWEEP_FIELDS, add_flag
from hol2lfd_qt.app.outputs import files_under, owned_files
from hol2lfd_qt.app.pipeline import load_hologram, run_recipe_staged
from hol2lfd_qt.app.views import (
    PixelAperture,
    PixelPosition,
    ViewAngles,
    render_one,
    view_file,
    write_one,
)
from hol2lfd_qt.commands import nrsh13
from hol2lfd_qt.commands.inputs import (
    add_aperture_flag,
    add_input_flags,
    angle_aperture_value,
    recipe_from_args,
    sweep_flags,
)
from hol2lfd_qt.errors import Cancelled, ParameterError
from hol2lfd_qt.progress import TerminalBar, drive

#: The sweep parameters both commands take; ``sweep`` adds every other flagged field of
#: the table (SWEEP_FIELDS), so a field added there gets its flag here.
_COMMON = ("distance_m", "engine", "view", "float64_phase")


def _common(p: argparse.ArgumentParser, *, render: bool) -> None:
    add_input_flags(p)
    add_flag(p, "distance_m")
    add_aperture_flag(
        p,
        pixel=render,
        default_text="the preset's, else " + ("0 (the whole hologram)" if render else "6"),
    )
    add_flag(
        p,
        "engine",
        help="default: the preset's, else auto = fast (reference for "
        "nrsh-orthographic and pixel-mode apertures)",
    )
    add_flag(p, "view")
    add_flag(p, "float64_phase")
    p.add_argument(
        "--npy", action="store_true", help="also save the float image before quantisation (.npy)"
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="reconstruct one view (NRSH semantics) to a PNG")
    _common(p, render=True)
    for name in ("h_angle_deg", "v_angle_deg"):
        add_flag(p, name, help_extra="with --aperture RxC: the old spelling of --h-pos/--v-pos")
    for name in ("h_pos", "v_pos"):
        add_flag(p, name)
    p.add_argument(
        "-o", "--out", type=Path, help="output PNG, or a folder for the NRSH-named PNG (default: .)"
    )
    nrsh13.add_render_flags(p)
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the output PNG (and .npy) if it exists (default: refused before rendering)",
    )
    p.set_defaults(func=cmd_render)

    p = sub.add_parser(
        "sweep", help="render the views of an angle sweep (NRSH-named PNGs + views.json)"
    )
    _common(p, render=False)
    for f in SWEEP_FIELDS:
        if f.flag and f.name not in (*_COMMON, "aperture_deg"):
            add_flag(p, f.name)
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
        "full-size view files (a preset whose [output] has views = false does the same)",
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
    nrsh13.add_render_flags(p)
    p.set_defaults(func=cmd_sweep)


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


def render_recipe(args):
    """The recipe of the ``render`` flags: the render's aperture defaults to 0 (the whole
    hologram) without a preset; a pixel aperture stays out of the sweep table."""
    sweep = sweep_flags(args, _COMMON) | angle_aperture_value(args, pixel=True)
    if args.aperture is None and not args.preset:
        sweep["aperture_deg"] = 0.0  # render: the whole hologram; sweep: SweepParams' 6
    return recipe_from_args(args, sweep)


def sweep_recipe(args):
    """The recipe of the ``sweep`` flags (the preset's values where a flag is not given)."""
    names = [f.name for f in SWEEP_FIELDS if f.flag and f.name != "aperture_deg"]
    sweep = sweep_flags(args, names) | angle_aperture_value(args)
    return recipe_from_args(args, sweep, device=args.device)


def _flag(args, name: str, *, field: str | None = None) -> float:
    """The value of one view flag (0 when not given), checked by ``field``'s table entry
    (default ``name``'s) and named by the flag given."""
    v = getattr(args, name)
    return 0.0 if v is None else FIELDS[field or name].check(v, where=FIELDS[name].flag)


def _viewpoint(args, aperture):
    """The render's tagged viewpoint: (h, v) positions for a pixel aperture, else angles."""
    pos = args.h_pos is not None or args.v_pos is not None
    angles = args.h_angle_deg is not None or args.v_angle_deg is not None
    if isinstance(aperture, PixelAperture):
        if angles and pos:
            raise ParameterError(
                "give --h-pos/--v-pos or --h-angle/--v-angle, not both", field="--h-pos"
            )
        if angles:  # the old spelling: a pixel aperture placed by --h-angle/--v-angle
            return PixelPosition(
                _flag(args, "h_angle_deg", field="h_pos"), _flag(args, "v_angle_deg", field="v_pos")
            )
        return PixelPosition(_flag(args, "h_pos"), _flag(args, "v_pos"))
    if pos:
        raise ParameterError(
            "--h-pos/--v-pos place a pixel-mode aperture (--aperture RxC); "
            "use --h-angle/--v-angle for angles",
            field="--h-pos",
        )
    return ViewAngles(_flag(args, "h_angle_deg"), _flag(args, "v_angle_deg"))


def _render_target(args, recipe, at, aperture) -> Path:
    """The PNG ``render`` writes (:func:`~hol2lfd_qt.app.views.view_file`); an existing one
    (or its .npy) is refused before the work unless ``--overwrite``."""
    out = view_file(recipe, at, aperture, args.out)
    targets = [out, out.with_suffix(".npy")] if recipe.output.npy else [out]
    for t in targets:
        if (t.exists() or t.is_symlink()) and not (args.overwrite and t.is_file()):
            why = "use --overwrite to replace it" if t.is_file() else "not a regular file"
            raise ParameterError(f"{t}: exists; {why}", field="--out")
    return out


def cmd_render(args) -> int:
    recipe = render_recipe(args)
    sw = recipe.sweep
    aperture = args.aperture if isinstance(args.aperture, PixelAperture) else sw.aperture
    at = _viewpoint(args, aperture)
    engine = args.engine or (sw.engine if args.preset else "auto")
    out = _render_target(args, recipe, at, aperture)
    holo = load_hologram(recipe)
    done, holo, recipe = nrsh13.render(args, recipe, holo, at, aperture, engine)
    if done is not None:
        return done
    view = render_one(
        recipe, holo, at, aperture=aperture, engine=engine, on_progress=TerminalBar("render")
    )
    write_one(recipe, view, out)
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
    recipe = sweep_recipe(args)
    values = nrsh13.flag_values(args)
    if values:  # the NRSH 13 flags over the preset's [nrsh] table
        recipe = recipe.replace(nrsh={**recipe.nrsh, **values})
    signals = getattr(args, "cancel", None)  # the CLI's SIGINT/SIGTERM token
    if signals is not None:
        signals.cooperative = True
    previous = files_under(args.out) & owned_files(args.out)
    bar, views, clock = TerminalBar("sweep"), [0], SweepClock()

    def on_event(ev) -> None:
        if ev.stage == "views" and ev.payload is not None:
            views[0] = ev.done
        if ev.stage == "load" and ev.message.startswith(nrsh13.NOTES):
            print(("\n" if bar.enabled else "") + ev.message, file=sys.stderr)
        clock(ev)
        bar(ev)

    gen = run_recipe_staged(
        recipe,
        args.out,
        overwrite=args.overwrite,
        write_views=recipe.output.views and not args.quilt_only,
        write_quilt=args.quilt or args.quilt_only or not recipe.output.views,
        data_dir=args.data_dir,
        cancel=signals.token if signals is not None else None,
        engine=args.engine,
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
