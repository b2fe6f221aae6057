"""CLI commands on hologram files: ``info``, ``synth``, ``demo``.

``info`` takes the pair as ``--real/--imag`` like ``render``/``sweep`` (``REAL IMAG`` as two
positional paths is the old spelling, still read).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hol2lfd_qt.app.pipeline import load_hologram, read_hologram, run_recipe_staged
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.app.sources import describe_lines, open_source, write_family
from hol2lfd_qt.app.synth import (
    PointSource,
    demo_config,
    demo_files,
    demo_geometry,
    make_demo_hologram,
    point_cloud_hologram,
)
from hol2lfd_qt.commands.inputs import add_source_flags, pair_of
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.hologram import memory_needed
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import load_config, save_config
from hol2lfd_qt.progress import TerminalBar, drive


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "info",
        help="describe a hologram file or EXR pair (family, format, size, pitch, ranges, memory)",
    )
    p.add_argument(
        "pair",
        nargs="*",
        type=Path,
        metavar="FILE | REAL IMAG",
        help="one hologram file (as --hologram), or the EXR pair as two paths (old spelling "
        "of --real REAL --imag IMAG)",
    )
    p.add_argument("--real", type=Path, help="real-part EXR")
    p.add_argument("--imag", type=Path, help="imaginary-part EXR")
    add_source_flags(p)
    p.add_argument("--config", type=Path, help="NRSH config (pitch, wavelengths)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("synth", help="write a synthetic hologram pair and its NRSH config")
    p.add_argument("out_dir", type=Path)
    p.add_argument("--scene", choices=["demo", "points"], default="demo")
    p.add_argument("--size", type=int, help="samples per side (default 2048; 256 with --family)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--half", action="store_true", help="store half floats instead of float32")
    p.add_argument(
        "--family",
        choices=["bcom", "interfere", "emergimg", "wut", "binary"],
        help="write a small hologram in that JPEG Pleno family's file layout instead (v7.3 "
        ".mat, EXR pair or WUT BMPs) with its config",
    )
    p.set_defaults(func=cmd_synth)

    p = sub.add_parser(
        "demo", help="make the demo hologram and render its quilt (no display needed)"
    )
    p.add_argument("-o", "--out", type=Path, default=Path("out"), help="output folder")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an output folder holding files this program did not make",
    )
    p.add_argument("--size", type=int, default=2048)
    p.set_defaults(func=cmd_demo)


def _fmt_bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.1f} GiB"


def hologram_report(holo, *, zero_pad: bool = True) -> dict:
    """Summary of a hologram with value ranges and memory estimates (JSON-ready)."""
    import numpy as np

    d = holo.summary()
    f = holo.field
    d["ranges"] = []
    for c in range(holo.channels):
        ch = f[:, :, c]
        d["ranges"].append(
            {
                "channel": c,
                "real": [float(ch.real.min()), float(ch.real.max())],
                "imag": [float(ch.imag.min()), float(ch.imag.max())],
                "amplitude_rms": float(np.sqrt(np.mean(np.abs(ch) ** 2))),
            }
        )
    d["memory_bytes"] = memory_needed(holo.shape, holo.channels, zero_pad=zero_pad)
    return d


def print_report(d: dict, out=None) -> None:
    out = out or sys.stdout
    wl = ", ".join(f"{w * 1e9:g}" for w in d["wavelengths_m"])
    print(
        f"{d['name']}: {d['width']} x {d['height']} samples, {d['channels']} channel(s)", file=out
    )
    print(
        f"  pitch        {d['pitch_m'][0] * 1e6:g} x {d['pitch_m'][1] * 1e6:g} um "
        f"({d['size_mm'][0]:.3f} x {d['size_mm'][1]:.3f} mm)",
        file=out,
    )
    print(f"  wavelengths  {wl} nm", file=out)
    for r in d["ranges"]:
        print(
            f"  channel {r['channel']}    real [{r['real'][0]:.4g}, {r['real'][1]:.4g}]  "
            f"imag [{r['imag'][0]:.4g}, {r['imag'][1]:.4g}]  rms |U| {r['amplitude_rms']:.4g}",
            file=out,
        )
    m = d["memory_bytes"]
    print(
        f"  memory       field {_fmt_bytes(m['field'])}, loading peak {_fmt_bytes(m['load_peak'])}, "
        f"one view {_fmt_bytes(m['reconstruct'])}, 48-view sweep {_fmt_bytes(m['sweep'])}",
        file=out,
    )
    for s in d.get("source", []):
        print(f"  file         {s}", file=out)


def cmd_info(args) -> int:
    pair_of(args)
    cfg = load_config(args.config) if args.config else None
    if args.hologram is not None or args.variable is not None or args.family is not None:
        return _info_source(args, cfg)
    missing = [f"--{n}" for n in ("real", "imag") if getattr(args, n) is None]
    if missing:
        raise ParameterError(
            f"missing {', '.join(missing)} (or give FILE, REAL IMAG or --hologram)",
            field=missing[0],
        )
    holo = read_hologram(args.real, args.imag, cfg)
    zero_pad = cfg.zero_pad if cfg is not None else True
    d = hologram_report(holo, zero_pad=zero_pad)
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        print_report(d)
    return 0


def _info_source(args, cfg) -> int:
    """``info`` of one hologram file (or a pair with --variable/--family): the usual
    report, then the dataset card (app.sources)."""

    if args.hologram is not None and (args.real or args.imag):
        raise ParameterError("give either FILE/--hologram or --real/--imag", field="--hologram")
    first = args.hologram if args.hologram is not None else args.real
    if first is None:
        raise ParameterError("missing FILE (or --hologram, or --real/--imag)", field="--hologram")
    src = open_source(first, args.imag, variable=args.variable, family=args.family)
    holo = src.load(cfg)
    d = hologram_report(holo.as_complex(), zero_pad=cfg.zero_pad if cfg is not None else True)
    d["dataset"] = card = src.describe()
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        print_report(d)
        print("\n".join(describe_lines(card)))
    return 0


def cmd_synth(args) -> int:
    if getattr(args, "family", None):
        return _synth_family(args)
    if args.size is None:
        args.size = 2048
    if not 16 <= args.size <= 16384 or args.size % 2:
        raise ParameterError(
            f"expected an even number of samples 16..16384, got {args.size}", field="--size"
        )
    geo = demo_geometry(args.size)
    if args.scene == "demo":
        holo = make_demo_hologram(args.size, args.seed)
        name = holo.name
    else:
        import numpy as np

        rng = np.random.default_rng(args.seed)
        z = geo["distance_m"]
        half = args.size * geo["pitch_m"] / 2
        pts = [
            PointSource(
                float(rng.uniform(-0.4, 0.4) * half),
                float(rng.uniform(-0.4, 0.4) * half),
                float(z * f),
            )
            for f in (0.8, 1.0, 1.25)
        ]
        name = f"points{args.size}"
        holo = point_cloud_hologram(
            pts, shape=(args.size, args.size), pitch_m=geo["pitch_m"], name=name
        )
    real, imag = write_pair(holo, args.out_dir, name=name, half=args.half)
    cfg = args.out_dir / f"{name}.txt"
    save_config(
        demo_config(name),
        cfg,
        header=f"Synthetic {args.scene} hologram {name} "
        f"(hol2lfd synth --seed {args.seed}); scaled focus distance {geo['distance_m']:.6g} m",
    )
    print(f"wrote {real}\nwrote {imag}\nwrote {cfg}\nsuggested distance: {geo['distance_m']:.6g} m")
    return 0


def _synth_family(args) -> int:
    """``synth --family``: a small hologram in the family's layout, with its config."""

    size = 256 if args.size is None else args.size
    if not 16 <= size <= 4096 or size % 4:
        raise ParameterError(
            f"expected a multiple of 4 samples 16..4096 for a family hologram, got {size}",
            field="--size",
        )
    res = write_family(args.family, args.out_dir, size=size, seed=args.seed)
    for f in res["files"]:
        print(f"wrote {f}")
    print(f"wrote {res['config']}")
    print(f"family tag: {res['tag']}\nsuggested distance: {res['distance_m']:.6g} m")
    return 0


def demo_recipe(size: int):
    """The demo preset's recipe for a ``size``-sample demo hologram: files made (or reused)
    in the cache, the geometry scaled to the size, config and quilt named after it."""
    from dataclasses import replace

    real, imag, _ = demo_files(size)
    name = real.name[: -len("_real.exr")]
    preset = load_preset("demo")
    return preset.replace(
        real=real,
        imag=imag,
        hologram_name=name,
        config=preset.config.with_overrides(name=name),
        sweep=preset.sweep.replace(distance_m=demo_geometry(size)["distance_m"]),
        output=replace(preset.output, name=name),
    )


def cmd_demo(args) -> int:
    """Make (or reuse) the demo hologram, render its sweep and quilt into ``args.out``.

    Uses presets/demo.toml (its geometry scaled to ``--size``, its fast engine) through
    the recipe pipeline; writes the NRSH-named views and views.json to
    ``<out>/<name>_views/`` and the quilt ``<name>_qs8x6a0.75.png``.
    """

    recipe = demo_recipe(args.size)
    holo = load_hologram(recipe)
    print_report(hologram_report(holo))
    print(f"  config       {demo_files(args.size)[2]}")
    print(
        f"  focus        {demo_geometry(args.size)['distance_m'] * 1e3:.3f} mm (thesis "
        f"geometry scaled to {args.size} samples)"
    )
    signals = getattr(args, "cancel", None)  # the CLI's SIGINT/SIGTERM token
    if signals is not None:
        signals.cooperative = True
    result = drive(
        run_recipe_staged(
            recipe,
            args.out,
            overwrite=getattr(args, "overwrite", False),
            views_subdir=f"{holo.name}_views",
            hologram=holo,
            write_views=True,
            cancel=signals.token if signals is not None else None,
        ),
        TerminalBar(f"demo sweep ({recipe.sweep.engine})"),
    )
    print(
        f"  sweep        {len(result.sweep.views)} views, {recipe.sweep.engine} engine, "
        f"{result.timings['sweep_s']:.1f} s"
    )
    print(f"  views        {result.files['views']}")
    print(f"  quilt        {result.files['quilt']}")
    return 0
