"""16K in 24 GiB: time and peak memory of the sweep and quilt paths at 8192² and 16384².

    .venv/bin/python benchmarks/bench_16k.py                       # 8192² and 16384²
    .venv/bin/python benchmarks/bench_16k.py --sizes 4096 --views 4  # a quick look
    /usr/bin/time -v .venv/bin/python benchmarks/bench_16k.py --sizes 16384

The hologram is synthetic and quick to make: a few point sources, made by one inverse
FFT per colour of their spectrum (outer products of 1-D exponentials) times the inverse
ASM transfer function (dices16k config: 640/532/473 nm, 0.4 µm, zero padding), stored
once as a complex64 ``.npy`` in ``--cache`` and reused. z = 1.7 mm × size/4096, ψ = 6°,
θ = −20…20°, fast engine at its defaults.

Each measurement runs in a fresh child process (its peak RSS is ``ru_maxrss``): the
hologram read into memory (as ``read_pair`` would hold it), then ``run_recipe`` as the
CLI runs it — ``quilt``: the views into the quilt (``--quilt-only``: each view fitted
into its tile as it is made, no view files, no full-size view kept); ``sweep``: the
NRSH-named 16-bit PNGs and views.json (``hol2lfd sweep -o``: written by the writer pool
while the next views compute, no image kept in memory). A last child asks the
reference engine for one view: it must refuse before any work, naming the memory it
would need. Figures are printed as a table and written as JSON with ``--json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

CONFIG = ROOT / "configs" / "bcom" / "dices16k.txt"
#: (x, y) as fractions of the size, depth as a multiple of z
POINTS = [
    (0.0, 0.0, 1.0),
    (0.3, 0.25, 1.0),
    (-0.35, -0.1, 1.0),
    (0.2, -0.3, 1.2),
    (-0.2, 0.3, 0.85),
]


def distance_m(n: int) -> float:
    return 1.7e-3 * n / 4096


def make_hologram(n: int, cache: Path) -> Path:
    """The cached ``points_<n>.npy`` (complex64 (n, n, 3)); made when missing.

    Parameters
    ----------
    n : int
        Size in pixels.
    cache : Path
        Folder of the cached files.

    Returns
    -------
    Path
        The .npy file.
    """
    from hol2lfd_qt.io.nrsh_config import load_config
    from hol2lfd_qt.optics.engines.orthographic import transfer_block
    from hol2lfd_qt.optics.kernels import propagation as prop
    from hol2lfd_qt.optics.kernels.backend import fft

    path = cache / f"points_{n}.npy"
    if path.is_file():
        return path
    cache.mkdir(parents=True, exist_ok=True)
    cfg = load_config(CONFIG)
    p, z = cfg.pixel_pitch[0], distance_m(n)
    tmp = path.with_suffix(".part.npy")
    out = np.lib.format.open_memmap(tmp, mode="w+", dtype=np.complex64, shape=(n, n, 3))
    k = np.arange(n)
    f = prop.nrsh_frequencies(n, p).astype(np.float64)
    t0 = time.perf_counter()
    for c, lam in enumerate(cfg.wlen):
        spec = np.zeros((n, n), np.complex64)
        for x, y, dz in POINTS:
            r, col = (0.5 + y) * n, (0.5 + x) * n
            ey = np.exp(-2j * np.pi * k * r / n).astype(np.complex64)
            ex = np.exp(-2j * np.pi * k * col / n).astype(np.complex64)
            # depth dz·z: the spherical wave a point at (r, col) sends back to the plane
            for r0 in range(0, n, 1024):
                blk = transfer_block(f[r0 : r0 + 1024], f, wavelength_m=lam, distance_m=-dz * z)
                blk *= ey[r0 : r0 + 1024, None]
                blk *= ex[None, :]
                spec[r0 : r0 + 1024] += blk
        fft(spec, (0, 1), inverse=True)
        spec *= np.float32(1.0 / np.abs(spec).max())
        out[:, :, c] = spec
        del spec
        print(f"  made colour {c} of {n}² ({time.perf_counter() - t0:.0f} s)", flush=True)
    out.flush()
    del out
    tmp.rename(path)
    return path


CHILD = """
import json, resource, sys, tempfile, time
from pathlib import Path
import numpy as np
sys.path.insert(0, {src!r})
t0 = time.perf_counter()
from hol2lfd_qt import Hologram
from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.app.pipeline import run_recipe
from hol2lfd_qt.io.nrsh_config import load_config
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.progress import drive
cfg = load_config({config!r})
field = np.load({npy!r})
holo = Hologram(field=field, pitch=cfg.pixel_pitch, wavelengths=cfg.wlen, name="points")
del field
t_load = time.perf_counter() - t0
sp = SweepParams(distance_m={z!r}, h_range_deg=(-20, 20), cols={views}, rows=1,
                 aperture_deg=6, view={view!r}, engine="fast")
recipe = Recipe(name="points", config=cfg, sweep=sp)
with tempfile.TemporaryDirectory(dir={out!r}) as tmp:
    res = drive(run_recipe(recipe, hologram=holo, out_dir=tmp, views_dir=tmp,
                           write_views={views_files!r}, write_quilt={quilt!r}))
    size = sum(p.stat().st_size for p in Path(tmp).iterdir())
v0 = res.sweep.views[0].image
print(json.dumps({{"load_s": t_load, "total_s": time.perf_counter() - t0,
                  "timings": res.timings, "view_shape": list(v0.shape),
                  "bytes_written": size,
                  "peak_rss_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}}))
"""

REFUSE = """
import json, sys
import numpy as np
sys.path.insert(0, {src!r})
from hol2lfd_qt import Hologram
from hol2lfd_qt.io.nrsh_config import load_config
from hol2lfd_qt.optics.engines.reference import ReferenceEngine
cfg = load_config({config!r})
holo = Hologram(field=np.load({npy!r}, mmap_mode="r"), pitch=cfg.pixel_pitch,
                wavelengths=cfg.wlen, name="points")
try:
    eng = ReferenceEngine(holo, cfg, distance_m={z!r})
    eng.view_amplitude(h_angle_deg=0, v_angle_deg=0, aperture_deg=6, view="perspective")
    print(json.dumps({{"refused": False}}))
except Exception as err:
    print(json.dumps({{"refused": True, "exception": type(err).__name__, "message": str(err)}}))
"""


def child(code: str, timeout: float) -> dict:
    """Run ``code`` in a fresh interpreter; its last stdout line as JSON (or the error)."""
    t = time.perf_counter()
    try:
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:.0f} s"}
    if out.returncode != 0:
        tail = (out.stderr or out.stdout).strip().splitlines()[-3:]
        return {"error": " | ".join(tail), "wall_s": time.perf_counter() - t}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[8192, 16384])
    ap.add_argument("--views", type=int, default=48)
    ap.add_argument("--views-models", nargs="+", default=["orthographic", "perspective"])
    ap.add_argument(
        "--paths",
        nargs="+",
        default=["quilt", "sweep"],
        choices=["quilt", "sweep"],
    )
    ap.add_argument("--cache", type=Path, default=Path("/tmp/hol2lfd_bench16k"))
    ap.add_argument("--timeout", type=float, default=3600)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    rows = []
    for n in args.sizes:
        t = time.perf_counter()
        npy = make_hologram(n, args.cache)
        print(f"{n}²: hologram {npy} ({time.perf_counter() - t:.0f} s)", flush=True)
        common = dict(src=str(ROOT / "src"), config=str(CONFIG), npy=str(npy), z=distance_m(n))
        for view in args.views_models:
            for path in args.paths:
                code = CHILD.format(
                    **common,
                    views=args.views,
                    view=view,
                    out=str(args.cache),
                    views_files=path == "sweep",
                    quilt=path == "quilt",
                )
                r = child(code, args.timeout)
                rows.append({"size": n, "view": view, "path": path, **r})
                print(json.dumps(rows[-1]), flush=True)
        r = child(REFUSE.format(**common), args.timeout)
        rows.append({"size": n, "view": "reference", "path": "refuse", **r})
        print(json.dumps(rows[-1]), flush=True)
    print()
    print(
        "| size | view model | path | views | load s | sweep s | write s | total s | peak RSS GiB |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if r["path"] == "refuse" or "error" in r:
            print(
                f"| {r['size']} | {r['view']} | {r['path']} | {r.get('message', r.get('error'))} |"
            )
            continue
        tm = r["timings"]
        print(
            f"| {r['size']}² | {r['view']} | {r['path']} | {args.views} | {r['load_s']:.1f} | "
            f"{tm['sweep_s']:.1f} | {tm['write_s']:.1f} | {r['total_s']:.1f} | "
            f"{r['peak_rss_gib']:.2f} |"
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0 if all("error" not in r for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
