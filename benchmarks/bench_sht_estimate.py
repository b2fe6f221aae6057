"""The SHT run estimate against real runs (issue 26, 5): estimated and measured seconds and
peak memory for a range of objects, point counts and lmax.

Each case runs in a fresh Python process (as ``hol2lfd sht`` does): the plan's estimate is
taken there, just before the run, then the run is timed and its peak RSS increase read
(RSS sampled every 2 ms during the run, against the RSS before it). The machine's constants are probed once
first (cached like the application's). Prints a Markdown table.

    PYTHONPATH=src python benchmarks/bench_sht_estimate.py [--quick]
"""

from __future__ import annotations

import json
import subprocess
import sys

CASES = [
    # (object, size µm, lmax or 0 for the band limit, backend)
    ("three", 3, 0, "ducc0"),
    ("three", 20, 0, "ducc0"),
    ("three", 60, 1024, "ducc0"),
    ("three", 120, 2048, "ducc0"),
    ("layers", 3, 0, "ducc0"),
    ("layers", 10, 0, "ducc0"),
    ("layers", 20, 0, "ducc0"),
    ("random:10000", 5, 100, "ducc0"),
    ("random:100000", 5, 60, "ducc0"),
    ("ball", 3, 0, "ducc0"),
    ("ball", 6, 0, "ducc0"),
    ("ball", 10, 0, "ducc0"),
    ("three", 3, 256, "pyshtools"),
    ("three", 3, 256, "pyshtools-fortran"),
]

CHILD = r"""
import json, sys, time
import numpy as np
import psutil
kind, size_um, lmax, backend = json.loads(sys.argv[1])
size = size_um * 1e-6
lam = 0.5e-6
from hol2lfd_qt.sht.field import compute_spherical_field, plan
from hol2lfd_qt.sht.objects import PointCloud
if kind.startswith("random:"):
    n = int(kind.split(":")[1])
    rng = np.random.default_rng(0)
    p = rng.normal(size=(n, 3)); p *= size / np.linalg.norm(p, axis=1).max()
    obj = PointCloud(p, rng.uniform(0.5, 1, n))
else:
    from hol2lfd_qt.gui.sht_jobs import example_object
    obj = example_object(kind, size_m=size, wavelength_m=lam)
kw = dict(wavelength_m=lam, radius_m=3 * size, lmax=lmax or None, backend=backend)
import warnings; warnings.simplefilter("ignore")
est = plan(obj, **kw).estimate
import threading
proc = psutil.Process()
rss0 = proc.memory_info().rss
peak = rss0
done = threading.Event()
def watch():
    global peak
    while not done.is_set():
        peak = max(peak, proc.memory_info().rss)
        done.wait(0.002)
w = threading.Thread(target=watch); w.start()
t = time.perf_counter()
sph = compute_spherical_field(obj, **kw)
dt = time.perf_counter() - t
done.set(); w.join()
peak = max(peak, proc.memory_info().rss)
print(json.dumps(dict(kind=kind, n=obj.n, lmax=sph.lmax, backend=backend, est_s=est.seconds,
    real_s=dt, est_mib=est.memory_bytes / 2**20, peak_mib=max(peak - rss0, 0) / 2**20,
    spectrum=est.spectrum, basis=est.basis, timings=sph.timings)))
"""


def main(argv: list[str]) -> int:
    cases = CASES[:6] if "--quick" in argv else CASES
    from hol2lfd_qt.sht.estimate import machine_constants

    for be in sorted({c[3] for c in cases}):
        machine_constants(be)  # the probe, once per backend (cached)
    print(
        "| object | sources | lmax | backend | spectrum | est. s | real s | real/est | "
        "est. MiB | peak MiB | peak/est |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for case in cases:
        r = subprocess.run(
            [sys.executable, "-c", CHILD, json.dumps(case)],
            capture_output=True,
            text=True,
            timeout=900,
        )
        if r.returncode:
            print(f"| {case} | failed: {r.stderr.strip().splitlines()[-1]} |")
            continue
        d = json.loads(r.stdout.strip().splitlines()[-1])
        print(
            f"| {d['kind']} {case[1]} µm | {d['n']:,} | {d['lmax']} | {d['backend']} | "
            f"{d['spectrum']} | {d['est_s']:.3g} | {d['real_s']:.3g} | "
            f"{d['real_s'] / d['est_s']:.2f} | {d['est_mib']:.0f} | {d['peak_mib']:.0f} | "
            f"{d['peak_mib'] / d['est_mib']:.2f} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
