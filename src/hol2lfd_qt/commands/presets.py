"""CLI ``presets``: list the preset library, show one, check a dataset against it.

::

    hol2lfd presets                          # table of the shipped presets
    hol2lfd presets show dices4k [--json]    # everything a preset says
    hol2lfd presets check dices4k --data-dir ~/holograms [--no-checksum]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hol2lfd_qt.app.presets import check_dataset, list_presets, load_preset, preset_to_dict
from hol2lfd_qt.progress import TerminalBar, drive


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("presets", help="list, show and check the preset library (BCOM datasets)")
    p.add_argument(
        "--dir", type=Path, default=None, help="presets folder (default: the shipped presets/)"
    )
    p.set_defaults(func=cmd_list)
    ps = p.add_subparsers(dest="presets_command", metavar="ACTION")

    s = ps.add_parser("list", help="list the presets (the default)")
    s.set_defaults(func=cmd_list)

    s = ps.add_parser("show", help="print a preset: dataset, sources, config, sweep, quilt")
    s.add_argument("name", help="preset name or .toml path")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_show)

    s = ps.add_parser("check", help="verify that the files a preset expects are present and match")
    s.add_argument("name", help="preset name or .toml path")
    s.add_argument("--data-dir", type=Path, required=True, help="folder holding the EXR pair")
    s.add_argument(
        "--no-checksum", action="store_true", help="skip the SHA-256 checksums (slow for 16K sets)"
    )
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_check)


def _load(name, folder):
    p = Path(name)
    if folder is not None and not p.suffix and not p.exists():
        p = Path(folder) / f"{name}.toml"
    return load_preset(p)


def cmd_list(args) -> int:
    rows = []
    for path in list_presets(args.dir):
        pr = load_preset(path)
        ds = pr.dataset
        size = f"{ds.width}x{ds.height}" if ds.width != "unknown" else "unknown"
        if ds.synthetic:
            size = f"{ds.size}x{ds.size}"
        sw = pr.sweep
        rows.append(
            (
                pr.name,
                size,
                f"{pr.config.pixel_pitch[0] * 1e6:g}",
                f"{sw.distance_m * 1e3:g}",
                f"{sw.h_range_deg[0]:g}..{sw.h_range_deg[1]:g}",
                f"{sw.aperture_deg:g}",
                f"{sw.cols}x{sw.rows}",
                sw.engine,
                str(len(ds.unknown)),
            )
        )
    head = (
        "name",
        "size",
        "pitch_um",
        "z_mm",
        "theta_deg",
        "psi_deg",
        "views",
        "engine",
        "unknown",
    )
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    for r in [head, *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
    return 0


def cmd_show(args) -> int:
    pr = _load(args.name, getattr(args, "dir", None))
    d = preset_to_dict(pr)
    d["path"] = str(pr.path) if pr.path else None
    d["config_resolved"] = {k: v for k, v in pr.config.to_dict().items() if k != "extra"}
    d["hologram_files"] = (
        [p.name for p in pr.hologram_files(Path("."))]
        if not pr.dataset.synthetic
        else ["(synthetic, generated on first use)"]
    )
    if args.json:
        print(json.dumps(d, indent=2, default=str))
        return 0
    print(f"{pr.name} (version {pr.version}): {pr.description}")
    print(f"  file: {pr.path}")
    for section in ("dataset", "config_resolved", "sweep", "quilt", "output"):
        print(f"[{section}]")
        for k, v in d[section].items():
            if v in (None, "", [], {}) or (
                section == "dataset" and k in ("size", "seed") and not pr.dataset.synthetic
            ):
                continue
            print(f"  {k} = {v}")
    return 0


def cmd_check(args) -> int:
    pr = _load(args.name, getattr(args, "dir", None))
    checks = drive(
        check_dataset(pr, args.data_dir, checksums=not args.no_checksum),
        TerminalBar(f"check {pr.name}"),
    )
    failed = [c for c in checks if c.ok is False]
    if args.json:
        print(
            json.dumps(
                {
                    "preset": pr.name,
                    "data_dir": str(args.data_dir),
                    "ok": not failed,
                    "checks": [
                        {
                            "item": c.item,
                            "ok": c.ok,
                            "message": c.message,
                            "path": str(c.path) if c.path else None,
                        }
                        for c in checks
                    ],
                },
                indent=2,
            )
        )
    else:
        for c in checks:
            mark = {True: "ok     ", False: "FAILED ", None: "unknown"}[c.ok]
            print(f"{mark} {c.item:<14} {c.message}")
        print(
            f"{pr.name}: {'all expectations met' if not failed else f'{len(failed)} failed'}"
            f" ({sum(c.ok is None for c in checks)} not checkable: value unknown)",
            file=sys.stderr if failed else sys.stdout,
        )
    return 1 if failed else 0
