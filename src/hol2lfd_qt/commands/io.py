"""CLI commands on hologram files: ``info``, ``synth``, ``demo``.

``info`` takes the pair as ``--real/--imag`` like ``render``/``sweep`` (``REAL IMAG`` as two
positional paths is the old spelling, still read).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hol2lfd_qt.commands.inputs import pair_of
from hol2lfd_qt.errors import ParameterError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("info", help="describe an EXR hologram pair (size, pitch, ranges, memory)")
    p.add_argument(
        "pair",
        nargs="*",
        type=Path,
        metavar="REAL IMAG",
        help="the EXR pair as two paths (old spelling of --real REAL --imag IMAG)",
    )
    p.add_argument("--real", type=Path, help="real-part EXR")
    p.add_argument("--imag", type=Path, help="imaginary-part EXR")
    p.add_argument("--config", type=Path, help="NRSH config (pitch, wavelengths)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("synth", help="write a synthetic hologram pair and its NRSH config")
    p.add_argument("out_dir", type=Path)
    p.add_argument("--scene", choices=["demo", "points"], default="demo")
    p.add_argument("--size", type=int, default=2048, help="samples per side (default 2048)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--half", action="store_true", help="store half floats instead of float32")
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

    from hol2lfd_qt.hologram import memory_needed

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
    from hol2lfd_qt.app.pipeline import read_hologram
    from hol2lfd_qt.io.nrsh_config import load_config

    pair_of(args)
    missing = [f"--{n}" for n in ("real", "imag") if getattr(args, n) is None]
    if missing:
        raise ParameterError(f"missing {', '.join(missing)} (or give REAL IMAG)", field=missing[0])
    cfg = load_config(args.config) if args.config else None
    holo = read_hologram(args.real, args.imag, cfg)
    zero_pad = cfg.zero_pad if cfg is not None else True
    d = hologram_report(holo, zero_pad=zero_pad)
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        print_report(d)
    return 0


def cmd_synth(args) -> int:
    from hol2lfd_qt.app.synth import (
        PointSource,
        demo_config,
        demo_geometry,
        make_demo_hologram,
        point_cloud_hologram,
    )
    from hol2lfd_qt.io.exr import write_pair
    from hol2lfd_qt.io.nrsh_config import save_config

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


def demo_recipe(size: int):
    """The demo preset's recipe for a ``size``-sample demo hologram: files made (or reused)
    in the cache, the geometry scaled to the size, config and quilt named after it."""
    from dataclasses import replace

    from hol2lfd_qt.app.presets import load_preset
    from hol2lfd_qt.app.synth import demo_files, demo_geometry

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
    from hol2lfd_qt.app.pipeline import load_hologram, run_recipe_staged
    from hol2lfd_qt.app.synth import demo_files, demo_geometry
    from hol2lfd_qt.progress import TerminalBar, drive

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
