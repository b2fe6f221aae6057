"""CLI ``ctc``: the JPEG Pleno Common Test Conditions workflows (docs/ctc.md).

::

    hol2lfd ctc list
    hol2lfd ctc show dices16k
    hol2lfd ctc views dices16k --data-dir ~/holograms -o out/
    hol2lfd ctc compare ORIGINAL DECODED... --preset dices16k [--rates 0.3 1.5 6]
            [--rates-file F] [--codec NAME...] [--anchor anchor.json] [--csv F]
            [--bd-csv F] [--json F] [--plot F] [--save-views DIR]
    hol2lfd ctc quantise HOLOGRAM --preset dices16k -o gt16.npz [--bits 16]
    hol2lfd ctc video dices16k --data-dir ~/holograms -o out/ [--decoded FILE]
            [--quilt PRESET]
    hol2lfd ctc example out/ [--size 256] [--bits 2 3 4 6 8]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.app.quilts import quilt_filename
from hol2lfd_qt.ctc import list_holograms, load_hologram
from hol2lfd_qt.ctc.compare import Decoded, _finite, compare, load_curves
from hol2lfd_qt.ctc.example import write_example
from hol2lfd_qt.ctc.files import default_codecs, expand_paths, load_field, rate_from_name
from hol2lfd_qt.ctc.outputs import ViewWriter, bd_csv, bd_report, summary_lines
from hol2lfd_qt.ctc.probe import check_inputs, check_outputs
from hol2lfd_qt.ctc.quantise import quantise_field, save_quantised
from hol2lfd_qt.ctc.rates import parse_rates, read_rates_file
from hol2lfd_qt.ctc.rdplot import save_rd_plot
from hol2lfd_qt.ctc.render import check_supported, read_clip, render_views, write_views
from hol2lfd_qt.ctc.video import video_name, write_quilt_video, write_scan_video
from hol2lfd_qt.errors import Hol2LFDError, HologramFileError, ParameterError
from hol2lfd_qt.io.atomic import atomic_path, write_text
from hol2lfd_qt.progress import TerminalBar, drive


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ctc", help="JPEG Pleno CTC: views, compare (PSNR/SSIM/VIFp, RD), videos")
    p.set_defaults(func=cmd_list)
    ps = p.add_subparsers(dest="ctc_command", metavar="ACTION")

    s = ps.add_parser("list", help="the CTC holograms (the default)")
    s.set_defaults(func=cmd_list)

    s = ps.add_parser("show", help="one CTC hologram: cfg, views, rates, scan path, data")
    s.add_argument("preset", help="CTC hologram name (see 'ctc list') or a .toml path")
    s.set_defaults(func=cmd_show)

    s = ps.add_parser("views", help="render the CTC views as NRSH does (16-bit PNGs)")
    _source_args(s)
    s.add_argument("-o", "--out", type=Path, required=True, help="output folder")
    s.add_argument("--subjective", action="store_true", help="the subjective test's views")
    s.add_argument("--clip-from", type=Path, help="reuse the clip limits of a ctc_views.json")
    s.add_argument("--prefix", default="", help="NRSH name prefix (e.g. ObjTest_holo_GT_)")
    s.set_defaults(func=cmd_views)

    _compare_args(ps)

    s = ps.add_parser("quantise", help="the CTC anchors' 16-bit quantiser (mid-rise)")
    s.add_argument("hologram", type=Path, help="hologram file")
    s.add_argument("-p", "--preset", required=True, help="CTC hologram name or .toml path")
    s.add_argument("-o", "--out", type=Path, required=True, help="output .npz")
    s.add_argument("--bits", type=int, default=16, help="bits per part (default 16)")
    s.add_argument("--method", default="hybrid", choices=("hybrid", "gss", "noclip"))
    s.add_argument("--dequantised", type=Path, help="also write the dequantised field (.npy)")
    s.add_argument("--variable", help="variable to read from a .mat file")
    s.set_defaults(func=cmd_quantise)

    s = ps.add_parser("video", help="scan-path video (mp4, H.264 -qp 0) or quilt video")
    _source_args(s)
    s.add_argument("-o", "--out", type=Path, required=True, help="output folder")
    s.add_argument("--decoded", type=Path, help="side by side: original | decoded")
    s.add_argument("--gap", type=int, default=40, help="grey gap between the sides (px)")
    s.add_argument("--fps", type=float, help="frames per second (default: the path's, 10)")
    s.add_argument("--lossless-rgb", action="store_true", help="code RGB exactly (libx264rgb)")
    s.add_argument("--quilt", metavar="PRESET", help="quilt video: a hol2lfd preset's sweep")
    s.add_argument(
        "--focus",
        type=float,
        nargs=3,
        metavar=("Z0", "Z1", "N"),
        help="quilt video over linspace(Z0, Z1, N) metres instead of the path's distances",
    )
    s.set_defaults(func=cmd_video)

    s = ps.add_parser("example", help="a synthetic original and decoded copies to try compare")
    s.add_argument("out", type=Path, help="output folder")
    s.add_argument("--size", type=int, default=256, help="hologram side in pixels (default 256)")
    s.add_argument("--bits", type=int, nargs="+", default=[2, 3, 4, 6, 8], help="bit depths")
    s.add_argument("--method", nargs="+", default=["hybrid", "noclip"],
                   choices=("hybrid", "gss", "noclip"), help="quantiser clip points")  # fmt: skip
    s.set_defaults(func=cmd_example)


def _compare_args(ps) -> None:
    s = ps.add_parser("compare", help="rate decoded holograms against the original")
    s.add_argument("original", type=Path, help="the original hologram file")
    s.add_argument("decoded", type=Path, nargs="+", help="decoded hologram files or folders")
    s.add_argument("-p", "--preset", required=True, help="CTC hologram name or .toml path")
    s.add_argument(
        "--rates",
        nargs="+",
        metavar="BPP",
        help="rate of each decoded file (bpp summed over colours), or each colour's own "
        "rate as R,G,B (e.g. 0.1,0.1,0.12)",
    )
    s.add_argument(
        "--rates-file",
        type=Path,
        metavar="CSV",
        help="rates per file: a CSV with a 'file' column and 'rate_bpp' or one column per "
        "colour (R,G,B)",
    )
    s.add_argument(
        "--codec",
        nargs="+",
        metavar="NAME",
        help="codec of each decoded file, or one for all (default: the file names' series)",
    )
    s.add_argument("--anchor", type=Path, help="a previous --json result: BD deltas against it")
    s.add_argument("--subjective", action="store_true", help="the subjective test's views")
    s.add_argument("--variable", help="variable to read from .mat files")
    s.add_argument("--csv", type=Path, help="write the per-view table as CSV")
    s.add_argument("--bd-csv", type=Path, help="write the Bjontegaard tables as CSV")
    s.add_argument("--json", type=Path, help="write everything as JSON")
    s.add_argument("--plot", type=Path, help="write the RD plot (PNG, SVG, PDF)")
    s.add_argument("--save-views", type=Path, help="also write the rendered PNGs here")
    s.set_defaults(func=cmd_compare)


def _source_args(s) -> None:
    s.add_argument("preset", help="CTC hologram name (see 'ctc list') or a .toml path")
    s.add_argument("--data-dir", type=Path, help="folder with the hologram file")
    s.add_argument("--file", type=Path, help="the hologram file (default: found in --data-dir)")
    s.add_argument("--variable", help="variable to read from a .mat file")


def _ctc(name):
    return load_hologram(name)


def _bar(label):
    return TerminalBar(label)


def hologram_path(ctc, data_dir: Path | None, file: Path | None) -> Path:
    """The hologram file: ``file`` (relative to ``data_dir``), else the first of the
    CTC hologram's expected files found in ``data_dir`` (or $HOL2LFD_DATA_DIR)."""

    if data_dir is None and os.environ.get("HOL2LFD_DATA_DIR"):
        data_dir = Path(os.environ["HOL2LFD_DATA_DIR"])
    if file is not None:
        p = file if file.is_absolute() or data_dir is None else data_dir / file
        if not p.exists():
            raise HologramFileError(f"{p}: file not found", p)
        return p
    if data_dir is None:
        raise HologramFileError(
            f"{ctc.name}: give --data-dir (or --file); where to get it: {ctc.url}"
        )
    for name in (*ctc.files[:1], ctc.mat_file):
        if name and (data_dir / name).exists():
            return data_dir / name
    want = " or ".join(n for n in (*ctc.files[:1], ctc.mat_file) if n)
    raise HologramFileError(
        f"{data_dir}: no {want} for {ctc.name} (where to get it: {ctc.url})", data_dir
    )


def cmd_list(args) -> int:
    rows = [("name", "family", "cfg", "views", "subj", "frames", "method", "colours")]
    for n in list_holograms():
        h = _ctc(n)
        try:
            subj = str(len(h.subjective_views()))
        except Exception:  # noqa: BLE001 - lists that NRSH could not pair either
            subj = "-"
        frames = str(h.scan.n_frames) if h.scan else "-"
        rows.append((n, h.family, h.cfg_name, str(len(h.objective_views())), subj, frames,
                     h.config.method, str(h.ncolors)))  # fmt: skip
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
    return 0


def cmd_show(args) -> int:
    h = _ctc(args.preset)
    c = h.config
    print(f"{h.name}: {h.title} ({h.family}); CTC file {h.mat_file}")
    print(f"cfg {h.cfg_file or c.name}: wlen {[f'{w * 1e9:g} nm' for w in c.wlen]}, pitch "
          f"{c.pixel_pitch[0] * 1e6:g} um, {c.method}, zero_pad {int(c.zero_pad)}, apod {int(c.apod)}, "
          f"perc_clip {int(c.perc_clip)} ({c.perc_value:g}), hist_stretch {int(c.hist_stretch)}, "
          f"save_intensity {int(c.save_intensity)}")  # fmt: skip
    if c.ref_wave_rad is not None:
        print(f"  ref_wave_rad {c.ref_wave_rad:g}")
    if h.resolution:
        print(f"resolution {h.resolution[0]} x {h.resolution[1]}")
    print(f"object-plane distance {h.object_distance_m():g} m")
    print(f"objective views ({len(h.objective_views())}, NRSH order):")
    for i, v in enumerate(h.objective_views()):
        print(f"  {i:3d}  {v.label()}")
    try:
        sv = h.subjective_views()
        print(f"subjective views ({len(sv)}): " + "; ".join(v.label() for v in sv))
    except Exception as err:  # noqa: BLE001 - shown, not fatal
        print(f"subjective views: none ({err})")
    print(
        f"rates (bpp): objective {list(h.objective_rates_bpp)}, subjective {list(h.subjective_rates_bpp) or '-'}"
    )
    if h.scan:
        s = h.scan
        print(
            f"scan path: {s.n_frames} frames at {s.fps:g} fps, aperture {list(s.aperture)} ({s.source})"
        )
    if h.unsupported():
        print(f"not renderable here: needs {h.unsupported()}")
    print(f"data: {h.url}; files {', '.join(h.files)}")
    if h.notes:
        print(f"notes: {h.notes}")
    return 0


def _load(ctc, path, variable=None):
    return load_field(path, ctc.config, variable=variable)


def cmd_views(args) -> int:
    ctc = _ctc(args.preset)
    check_supported(ctc)
    path = hologram_path(ctc, args.data_dir, args.file)
    holo = _load(ctc, path, args.variable)
    views = ctc.subjective_views() if args.subjective else ctc.objective_views()
    clip = read_clip(args.clip_from) if args.clip_from else None
    res = drive(render_views(holo, ctc.config, views, clip=clip, prefix=args.prefix), _bar("views"))
    paths = write_views(res, ctc.config, args.out, source=path.name)
    for vp, reason in res.skipped:
        print(f"skipped {vp.label()}: {reason}", file=sys.stderr)
    print(
        f"{len(paths)} view(s) in {paths[0].parent} (clip {res.clip[0]:.6g} .. {res.clip[1]:.6g})"
    )
    return 0


def _decoded_items(args, ctc, files):
    n, nc = len(files), len(ctc.config.wlen)
    if args.rates is not None and args.rates_file is not None:
        raise ParameterError("give --rates or --rates-file, not both", field="--rates-file")
    rates = parse_rates(args.rates, n, nc) if args.rates is not None else None
    table = read_rates_file(args.rates_file, ctc.config) if args.rates_file else {}
    if args.codec is not None and len(args.codec) not in (1, n):
        raise ParameterError(
            f"{len(args.codec)} codec name(s) for {n} decoded file(s)", field="--codec"
        )
    items = []
    series = default_codecs(files)
    for i, f in enumerate(files):
        total, per = rates[i] if rates is not None else table.get(f.name, (None, None))
        if total is None and rates is None:
            total = rate_from_name(f.name)
        codec = (
            (args.codec[i] if len(args.codec) > 1 else args.codec[0]) if args.codec else series[i]
        )
        items.append(Decoded(f.name, lambda f=f: _load(ctc, f, args.variable), total, codec, per))
    return items


def _outputs(args) -> dict:
    return {
        "--json": (args.json, False),
        "--csv": (args.csv, False),
        "--bd-csv": (args.bd_csv, False),
        "--plot": (args.plot, False),
        "--save-views": (args.save_views, True),
    }


def _write_results(args, ctc, res, anchor, sink) -> tuple[dict, list[str]]:
    """Write every output asked for from ``res`` (also a partial one); returns the BD
    report and the flags written."""
    import json

    report = bd_report(res, anchor)
    done = []
    if sink is not None:
        sink.finish(res.clip, res.skipped)
        done.append("--save-views")
    if args.csv:
        write_text(args.csv, res.to_csv())
        done.append("--csv")
    if args.bd_csv:
        write_text(args.bd_csv, bd_csv(report))
        done.append("--bd-csv")
    if args.json:
        doc = res.to_dict()
        doc.update(report)
        write_text(args.json, json.dumps(_finite(doc), indent=2) + "\n")
        done.append("--json")
    if args.plot:
        curves = {
            **({f"anchor {k}": v for k, v in anchor.items()} if anchor else {}),
            **res.curves(),
        }
        if not curves:
            print("no RD plot: no decoded file has a rate (give --rates)", file=sys.stderr)
        else:
            save_rd_plot(args.plot, curves, res.colours, title=ctc.title)
            done.append("--plot")
    return report, done


def _partial_error(err, res, written: list[str]):
    """``err`` with what was written before it (the decoded files rated so far)."""

    where = f" ({', '.join(written)})" if written else " (no output was asked for)"
    msg = f"{err}; the {len(res.decoded)} decoded file(s) rated before it are written{where}"
    if isinstance(err, HologramFileError):
        return HologramFileError(msg, *err.paths)
    return ParameterError(msg)


def _check_view_folders(files: list[Path]) -> None:
    """``--save-views`` puts each file's views in a folder named by its stem (the
    original's in ``GT``): refuse two files that would share one."""

    seen: dict[str, Path] = {}
    for f in files:
        stem = Path(f.name).stem
        if stem == "GT" or stem in seen:
            other = "the original's views" if stem == "GT" else str(seen[stem])
            raise ParameterError(
                f"{f} and {other} would share the folder {stem}/; rename one", field="--save-views"
            )
        seen[stem] = f


def cmd_compare(args) -> int:
    ctc = _ctc(args.preset)
    check_supported(ctc)
    check_outputs(_outputs(args))
    files = expand_paths(args.decoded)
    if args.save_views:
        _check_view_folders(files)
    items = _decoded_items(args, ctc, files)
    anchor = load_curves(args.anchor) if args.anchor else None
    check_inputs(args.original, files, ctc.config, variable=args.variable)
    original = _load(ctc, args.original, args.variable)
    views = ctc.subjective_views() if args.subjective else ctc.objective_views()
    sink = ViewWriter(ctc.config, args.save_views, args.original.name) if args.save_views else None
    partial: list = []
    try:
        res = drive(
            compare(original, items, ctc.config, views, sink=sink, partial=partial),
            _bar("compare"),
        )
    except Hol2LFDError as err:
        if not partial or not partial[0].decoded:
            raise
        _report, done = _write_results(args, ctc, partial[0], anchor, sink)
        raise _partial_error(err, partial[0], done) from None
    report, _done = _write_results(args, ctc, res, anchor, sink)
    print("\n".join(summary_lines(res, report)))
    return 0


def cmd_quantise(args) -> int:
    import numpy as np

    ctc = _ctc(args.preset)
    holo = _load(ctc, args.hologram, args.variable)
    q = quantise_field(holo.field, args.bits, method=args.method)
    save_quantised(q, args.out)
    if args.dequantised:
        with atomic_path(args.dequantised) as tmp, open(tmp, "wb") as fh:
            np.save(fh, q.dequantise())
    pts = ", ".join(f"{p.real:.6g}{p.imag:+.6g}i" for p in q.clip_points)
    print(f"{args.out}: {args.bits}-bit codes, clip points {pts}")
    return 0


def cmd_video(args) -> int:
    ctc = _ctc(args.preset)
    if ctc.scan is None and not (args.quilt and args.focus):
        raise ParameterError(
            f"{ctc.name} has no scan path in the CTC (use --quilt with --focus)", field="scan"
        )
    holo = _load(ctc, hologram_path(ctc, args.data_dir, args.file), args.variable)
    fps = args.fps or (ctc.scan.fps if ctc.scan else 10.0)
    if args.quilt:
        recipe = load_preset(args.quilt)
        if args.focus:
            import numpy as np

            z0, z1, n = args.focus
            if int(n) != n or not 1 <= n <= 10000:
                raise ParameterError(f"expected a frame count 1..10000, got {n:g}", field="--focus")
            zs = [float(z) for z in np.linspace(z0, z1, int(n))]
        else:
            zs = [f.distance_m for f in ctc.scan.frames()]
        path = args.out / quilt_filename(f"{ctc.cfg_name}_nFrames{len(zs)}", recipe.layout(), "mp4")
        out = drive(write_quilt_video(holo, recipe, zs, path, fps=fps), _bar("quilt video"))
    else:
        check_supported(ctc)
        frames = ctc.scan.frames()
        decoded = _load(ctc, args.decoded, args.variable) if args.decoded else None
        suffix = "_sbs" if decoded is not None else ""
        path = args.out / video_name(ctc.cfg_name, len(frames), fps, suffix=suffix)
        out = drive(
            write_scan_video(holo, ctc.config, frames, path, fps=fps, decoded=decoded,
                             gap=args.gap, lossless_rgb=args.lossless_rgb),
            _bar("video"),
        )  # fmt: skip
    print(out)
    return 0


def cmd_example(args) -> int:
    ex = drive(
        write_example(args.out, size=args.size, bits=tuple(args.bits), methods=tuple(args.method)),
        _bar("example"),
    )
    print(f"{ex.toml}\n{ex.original}\n{len(ex.decoded)} decoded copies in {ex.rates}")
    print(f"try: hol2lfd ctc compare {ex.original} {ex.rates} --preset {ex.toml} --plot rd.png")
    return 0
