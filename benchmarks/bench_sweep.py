"""Sweeps as users run them: ``hol2lfd sweep`` per-view cost against the engine's own.

    .venv/bin/python benchmarks/bench_sweep.py                      # 2048² and 4096²
    .venv/bin/python benchmarks/bench_sweep.py --sizes 1024 --views 1 4   # a quick look

For each size and view model (fast engine, θ −20…20°, ψ 6°, RGB, dices4k-like config
with z = 1.7 mm × size/4096), in fresh child processes:

* ``cli N``: ``hol2lfd sweep --real … --imag … --config … -o DIR`` with N views (EXR in,
  NRSH-named 16-bit PNGs and views.json out), wall time and peak RSS;
* ``quilt N``: the same job through ``run_recipe`` writing only the quilt;
* ``engine N``: the engine alone (``FastEngine.view_image`` over the same N angles),
  its child's wall time (interpreter, imports and EXR reading included, as for the CLI).

The per-view cost is (T(N) − T(1)) / (N − 1) for each path, in wall time and in CPU
time (user + system of the child, from ``wait4``). Across processes this difference is
at the mercy of the one-time preparation (it varies by ±0.7 s at 4096² on a shared
machine, as much as 20 views cost), so the figure of issue 16 (target ≤ 1.5) is
measured *within one run* as well (``--in-run``, the default): the engine child times
its views (last − first) / (N − 1); ``hol2lfd sweep --timings`` reports the same for the
CLI, from the first view's event to the end (the remaining views, every file, views.json
and the move into place); for ``--png-compression`` auto (the default) and none, and for
``--quilt-only``. Each path runs ``--rounds`` times, alternating; medians are reported.
The hologram is the cached point-source pair of ``bench_16k.py`` written once as an EXR
pair.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_16k  # noqa: E402
import numpy as np  # noqa: E402

ENGINE = """
import json, sys, time
import numpy as np
sys.path.insert(0, {src!r})
from hol2lfd_qt.io.exr import read_pair
from hol2lfd_qt.io.nrsh_config import load_config
from hol2lfd_qt.optics.engines.fast import FastEngine
from hol2lfd_qt.optics.params import SweepParams
cfg = load_config({config!r})
h = read_pair({real!r}, {imag!r}, pitch=cfg.pixel_pitch, wavelengths=cfg.wlen)
sp = SweepParams(distance_m={z!r}, h_range_deg=(-20, 20), cols={n}, rows=1, aperture_deg=6,
                 view={view!r}, engine="fast")
t0 = time.perf_counter()
eng = FastEngine(h, cfg, distance_m={z!r})
done = []
for th, ph in sp.angles_deg():
    eng.view_image(h_angle_deg=th, v_angle_deg=ph, aperture_deg=6, view={view!r})
    done.append(time.perf_counter())
per = (done[-1] - done[0]) / (len(done) - 1) if len(done) > 1 else None
print(json.dumps({{"seconds": time.perf_counter() - t0, "per_view_s": per}}))
"""

#: ``hol2lfd sweep --timings``: the in-run cost per view after the first
PER_VIEW = re.compile(r"\(([0-9.]+) s per view\)")
#: path -> extra ``hol2lfd sweep`` flags
CLI_PATHS = {
    "cli": [],
    "cli-none": ["--png-compression", "none"],
    "quilt-only": ["--quilt-only"],
}


def exr_pair(n: int, cache: Path) -> tuple[Path, Path]:
    """The cached EXR pair of the ``bench_16k`` hologram of size ``n``.

    Parameters
    ----------
    n : int
        Size in pixels.
    cache : Path
        Folder of the cached files.

    Returns
    -------
    (Path, Path)
        Real and imaginary EXR files.
    """
    from hol2lfd_qt import Hologram
    from hol2lfd_qt.io.exr import pair_paths, write_pair
    from hol2lfd_qt.io.nrsh_config import load_config

    real, imag = pair_paths(cache, f"points{n}")
    if not (real.is_file() and imag.is_file()):
        cfg = load_config(bench_16k.CONFIG)
        field = np.load(bench_16k.make_hologram(n, cache))
        write_pair(Hologram(field, cfg.pixel_pitch, cfg.wlen, name=f"points{n}"), cache)
    return real, imag


def timed(cmd: list[str]) -> dict:
    """Wall time and peak RSS (GiB, this child's own ``ru_maxrss`` via ``wait4``) of a
    command (its last stdout line, when JSON, merged in; the in-run cost per view of
    ``--timings`` as ``per_view_s``)."""
    t = time.perf_counter()
    with tempfile.TemporaryFile("w+") as so, tempfile.TemporaryFile("w+") as se:
        proc = subprocess.Popen(cmd, stdout=so, stderr=se)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t
        so.seek(0)
        se.seek(0)
        stdout, stderr = so.read(), se.read()
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd[:4]}: {stderr.strip().splitlines()[-1:]}")
    res = {
        "wall_s": wall,
        "cpu_s": usage.ru_utime + usage.ru_stime,
        "peak_rss_gib": usage.ru_maxrss / 2**20,
    }
    lines = stdout.strip().splitlines()
    if lines and lines[-1].startswith("{"):
        res.update(json.loads(lines[-1]))
    m = PER_VIEW.search(stderr)
    if m:
        res["per_view_s"] = float(m.group(1))
    return res


def run_path(path, n, view, views, real, imag, config, z) -> dict:
    """One child: ``path`` (a key of :data:`CLI_PATHS`, or ``engine``) at ``views`` views."""
    if path == "engine":
        fmt = dict(src=str(ROOT / "src"), config=str(config), real=str(real), imag=str(imag))
        fmt.update(z=z, n=views, view=view)
        return timed([sys.executable, "-c", ENGINE.format(**fmt)])
    with tempfile.TemporaryDirectory() as tmp:
        return timed(
            [
                str(Path(sys.executable).with_name("hol2lfd")),
                "sweep",
                "--real", str(real), "--imag", str(imag), "--config", str(config),
                "--distance", repr(z), "--aperture", "6", "--h-range", "-20", "20",
                "--cols", str(views), "--rows", "1", "--view", view, "--engine", "fast",
                "--timings", *CLI_PATHS[path], "-o", str(Path(tmp) / "out"),
            ]
        )  # fmt: skip


def median_runs(runs: list[dict]) -> dict:
    """The per-key median of several runs of one path."""
    return {k: float(np.median([r[k] for r in runs])) for k in runs[0] if runs[0][k] is not None}


def measure(n, view, args, real, imag, config, z) -> dict:
    """views -> path -> median figures, the paths alternating over ``args.rounds``."""
    paths = ["engine", *CLI_PATHS]
    out = {}
    for v in args.views:
        got = {p: [] for p in paths}
        for r in range(args.rounds):
            for p in paths[r % len(paths) :] + paths[: r % len(paths)]:
                got[p].append(run_path(p, n, view, v, real, imag, config, z))
        out[v] = {p: median_runs(got[p]) for p in paths}
    return out


def report(rows, views) -> None:
    """Print the three tables (absolute, across processes, in-run)."""
    print(
        "\n| size | view model | views | CLI s (peak GiB) | CLI none s | quilt-only s (peak GiB) | engine s |"
    )
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        for v, p in r["runs"].items():
            c, q = p["cli"], p["quilt-only"]
            print(
                f"| {r['size']}² | {r['view']} | {v} | {c['wall_s']:.1f} ({c['peak_rss_gib']:.2f}) "
                f"| {p['cli-none']['wall_s']:.1f} | {q['wall_s']:.1f} ({q['peak_rss_gib']:.2f}) "
                f"| {p['engine']['wall_s']:.1f} |"
            )
    lo, hi = min(views), max(views)
    if lo < hi:
        print(f"\nAcross processes, (T({hi}) − T({lo})) / {hi - lo}, wall (CPU) s per view:\n")
        print(
            "| size | view model | engine | CLI | ratio | CLI none | ratio | quilt-only | ratio |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            a, b = r["runs"][lo], r["runs"][hi]

            def per(path, key="wall_s", a=a, b=b):
                return (b[path][key] - a[path][key]) / (hi - lo)

            e = per("engine")
            cells = [f"{per('engine'):.3f} ({per('engine', 'cpu_s'):.3f})"]
            for path in CLI_PATHS:
                cells += [f"{per(path):.3f} ({per(path, 'cpu_s'):.3f})", f"{per(path) / e:.2f}"]
            print(f"| {r['size']}² | {r['view']} | " + " | ".join(cells) + " |")
    if hi > 1:
        print(f"\nWithin one run of {hi} views, (t_last − t_first) / {hi - 1}, s per view:\n")
        print(
            "| size | view model | engine | CLI | ratio | CLI none | ratio | quilt-only | ratio |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            p = r["runs"][hi]
            e = p["engine"]["per_view_s"]
            cells = [f"{e:.4f}"]
            for path in CLI_PATHS:
                cells += [f"{p[path]['per_view_s']:.4f}", f"{p[path]['per_view_s'] / e:.2f}"]
            print(f"| {r['size']}² | {r['view']} | " + " | ".join(cells) + " |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2048, 4096])
    ap.add_argument("--views", type=int, nargs="+", default=[1, 48])
    ap.add_argument("--view-models", nargs="+", default=["orthographic", "perspective"])
    ap.add_argument("--rounds", type=int, default=2, help="runs of each path (medians)")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/hol2lfd_bench16k"))
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    config = bench_16k.CONFIG
    rows = []
    for n in args.sizes:
        real, imag = exr_pair(n, args.cache)
        z = bench_16k.distance_m(n)
        for view in args.view_models:
            runs = measure(n, view, args, real, imag, config, z)
            rows.append({"size": n, "view": view, "runs": runs})
            print(json.dumps(rows[-1]), flush=True)
    report(rows, args.views)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
