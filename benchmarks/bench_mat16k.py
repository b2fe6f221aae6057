"""A 16384² RGB MATLAB v7.3 hologram read into complex64: time and peak memory.

    .venv/bin/python benchmarks/bench_mat16k.py                      # 16384², double
    .venv/bin/python benchmarks/bench_mat16k.py --size 4096 --dtype single   # a quick look

A child process writes ``--dir``/bench<size>.mat as MATLAB does for a large variable: the
MAT header in the HDF5 user block, ``CGH/Hol`` a (3, W, H) compound {real, imag} dataset of
float64 (``--dtype double``, 16 B per sample: 12 GiB at 16K) or float32, chunked 64 MATLAB
columns x H, written slab by slab (the writer never holds the field), plus
``CGH/setup/pp`` and ``CGH/setup/wlen``. The values are a cheap function of the position,
so the reader's result is checked at sampled columns.

A second, fresh child opens the file through ``io.source.open_source`` and reads it with
``HologramSource.load`` (io.mat: threaded slab reads straight into the complex64 result).
Its peak RSS (``ru_maxrss``) is compared with the field's bytes; the issue asks for at
most 1.1x. The file is removed at the end unless ``--keep``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
WAVELENGTHS = (640e-9, 532e-9, 473e-9)
PITCH = 0.4e-6
CHUNK = 64


def values(c: int, cols: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts of MATLAB columns ``cols`` (rows 0..n-1) of colour ``c``,
    as (len(cols), n) arrays (HDF5 order)."""
    rows = np.arange(n, dtype=np.float64)[None, :]
    cc = cols.astype(np.float64)[:, None]
    return np.cos(1e-3 * rows * (c + 1) + cc * 1e-4), np.sin(2e-3 * rows + cc * (c + 1) * 1e-4)


def write_file(path: Path, n: int, dtype: str) -> dict:
    import h5py

    from hol2lfd_qt.io.mat_write import mat_header

    part = np.float64 if dtype == "double" else np.float32
    comp = np.dtype([("real", part), ("imag", part)])
    t0 = time.perf_counter()
    with h5py.File(path, "w", userblock_size=512) as fh:
        g = fh.create_group("CGH")
        g.attrs["MATLAB_class"] = np.bytes_(b"struct")
        ds = g.create_dataset("Hol", shape=(3, n, n), dtype=comp, chunks=(1, CHUNK, n))
        ds.attrs["MATLAB_class"] = np.bytes_(dtype.encode())
        s = g.create_group("setup")
        s.attrs["MATLAB_class"] = np.bytes_(b"struct")
        for key, val in (("pp", [PITCH, PITCH]), ("wlen", list(WAVELENGTHS))):
            d = s.create_dataset(key, data=np.array(val).reshape(-1, 1))
            d.attrs["MATLAB_class"] = np.bytes_(b"double")
        buf = np.empty((CHUNK, n), dtype=comp)
        for c in range(3):
            for c0 in range(0, n, CHUNK):
                re, im = values(c, np.arange(c0, c0 + CHUNK), n)
                buf["real"], buf["imag"] = re, im
                ds[c, c0 : c0 + CHUNK, :] = buf
    with open(path, "r+b") as fh:
        fh.write(mat_header()[:128])
    return {"write_s": time.perf_counter() - t0, "file_bytes": path.stat().st_size}


def read_file(path: Path, n: int, threads: int | None) -> dict:
    from hol2lfd_qt.io.source import open_source

    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    t0 = time.perf_counter()
    src = open_source(path)
    holo = src.load(threads=threads)
    dt = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    f = holo.field
    ok = f.shape == (n, n, 3) and f.dtype == np.complex64
    for c in range(3):
        for col in (0, n // 3, n - 1):
            re, im = values(c, np.array([col]), n)
            ok &= np.allclose(f[:, col, c].real, re[0], atol=1e-6)
            ok &= np.allclose(f[:, col, c].imag, im[0], atol=1e-6)
    return {
        "read_s": dt,
        "field_bytes": f.nbytes,
        "peak_rss_bytes": peak,
        "baseline_rss_bytes": base,
        "ratio_peak_to_field": peak / f.nbytes,
        "ratio_above_baseline": (peak - base) / f.nbytes,
        "values_ok": bool(ok),
        "family": src.family,
        "variable": src.variable,
        "pitch": list(holo.pitch),
        "threads": threads or min(8, os.cpu_count() or 1),
    }


def child(argv: list[str]) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, *argv], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=16384)
    ap.add_argument("--dtype", choices=["double", "single"], default="double")
    ap.add_argument("--dir", type=Path, default=Path("/tmp"))
    ap.add_argument("--threads", type=int)
    ap.add_argument("--keep", action="store_true")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--_write", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--_read", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    path = a.dir / f"bench{a.size}_{a.dtype}.mat"
    if a._write:
        print(json.dumps(write_file(path, a.size, a.dtype)))
        return 0
    if a._read:
        print(json.dumps(read_file(path, a.size, a.threads)))
        return 0
    need = a.size * a.size * 3 * (16 if a.dtype == "double" else 8)
    free = shutil.disk_usage(a.dir).free
    if free < need * 1.1:
        print(f"not enough disk in {a.dir}: {need / 2**30:.1f} GiB needed, {free / 2**30:.1f} free")
        return 1
    common = ["--size", str(a.size), "--dtype", a.dtype, "--dir", str(a.dir)]
    res = {"size": a.size, "dtype": a.dtype}
    try:
        res.update(child([*common, "--_write"]))
        extra = ["--threads", str(a.threads)] if a.threads else []
        res.update(child([*common, "--_read", *extra]))
    finally:
        if not a.keep:
            path.unlink(missing_ok=True)
    g = 2**30
    print(
        f"{a.size}² RGB v7.3 ({a.dtype}, {res['file_bytes'] / g:.2f} GiB file): written in "
        f"{res['write_s']:.1f} s; read into complex64 in {res['read_s']:.1f} s "
        f"({res['file_bytes'] / g / res['read_s']:.2f} GiB/s, {res['threads']} threads); "
        f"field {res['field_bytes'] / g:.2f} GiB, peak RSS {res['peak_rss_bytes'] / g:.2f} GiB "
        f"= {res['ratio_peak_to_field']:.3f}x the field (baseline "
        f"{res['baseline_rss_bytes'] / 2**20:.0f} MiB); values {'ok' if res['values_ok'] else 'WRONG'}"
    )
    if a.json:
        a.json.write_text(json.dumps(res, indent=2))
    return 0 if res["values_ok"] and res["ratio_peak_to_field"] <= 1.1 else 1


if __name__ == "__main__":
    raise SystemExit(main())
