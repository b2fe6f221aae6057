"""The CTC's SSIM and VIFp on one 16-bit channel: the former implementation against the
strip-and-thread one, measured in one run.

    .venv/bin/python benchmarks/bench_ctc_metrics.py              # 2048² channel
    .venv/bin/python benchmarks/bench_ctc_metrics.py --size 1024 --repeat 3

The former implementation is kept verbatim in tests/ctc/reference_metrics.py (SSIM through
scikit-image on the edge-padded image, VIFp with whole-image filters). The new one
(hol2lfd_qt.ctc.metrics) filters in strips of 128 rows and runs the strips on threads
(SciPy's filters release the GIL). Printed: the best of ``--repeat`` interleaved runs per
variant, in wall-clock and in CPU seconds of the process (the CPU time is less disturbed
by other work on a shared machine; with threads it adds up the threads), the ratios to
the former one, and the difference of the values (they must agree to 1e-12).
``ssim+vifp`` is one channel rated as ``ctc compare`` rates it (both metrics in turn): the
allocator's state after the other metric changes how fast the strips' buffers come (glibc
raises its mmap threshold after large frees), which this row includes and the single rows
do not. ``--workers`` lists the thread counts to try (default 1 and the CPU count, at most
8). Times depend on the machine and on what else runs on it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests" / "ctc"))

from reference_metrics import ssim_reference, vifp_reference  # noqa: E402

from hol2lfd_qt.ctc import metrics as M  # noqa: E402


def pair(n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """A 16-bit speckled reconstruction stand-in and a noisy, slightly blurred copy."""
    env = np.outer(np.hanning(n) + 0.2, np.hanning(n) + 0.2)
    a = np.sqrt(rng.exponential(size=(n, n))) * env
    a = np.round(np.clip(a / np.percentile(a, 99), 0, 1) * 65535)
    b = 0.5 * (a + np.roll(a, 1, axis=1)) + rng.normal(0, 900, a.shape)
    return a.astype(np.uint16), np.clip(np.round(b), 0, 65535).astype(np.uint16)


def timed(fn) -> tuple[float, float, float]:
    """(wall seconds, CPU seconds of this process, the value) of one call."""
    t, c = time.perf_counter(), time.process_time()
    value = fn()
    return time.perf_counter() - t, time.process_time() - c, value


def rounds(fns: dict, repeat: int) -> dict:
    """Each function ``repeat`` times, interleaved (former, new, former, new…) so that all
    see the same load; per function the best wall and CPU times and the value."""
    got: dict = {k: ([], [], None) for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            w, c, v = timed(fn)
            got[k][0].append(w)
            got[k][1].append(c)
            got[k] = (got[k][0], got[k][1], v)
    return {k: (min(w), min(c), v) for k, (w, c, v) in got.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--workers", type=int, nargs="+")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args(argv)
    workers = args.workers or sorted({1, min(8, os.cpu_count() or 1)})
    a, b = pair(args.size, np.random.default_rng(0))
    out = {"size": args.size, "cpus": os.cpu_count(), "metrics": {}}
    print(f"{args.size}² uint16 channel, {os.cpu_count()} CPU(s), best of {args.repeat}")

    def both_old(a, b):
        return ssim_reference(a, b) + vifp_reference(a, b)

    def both_new(a, b, workers=None):
        return M.ssim(a, b, workers=workers) + M.vifp(a, b, workers=workers)

    cases = (("ssim", ssim_reference, M.ssim), ("vifp", vifp_reference, M.vifp),
             ("ssim+vifp", both_old, both_new))  # fmt: skip
    for name, old, new in cases:
        old(a[:64, :64], b[:64, :64])  # imports (scikit-image) outside the timing
        new(a[:64, :64], b[:64, :64])
        fns = {"former": lambda old=old: old(a, b)}
        fns.update({w: (lambda new=new, w=w: new(a, b, workers=w)) for w in workers})
        got = rounds(fns, args.repeat)
        t_old, c_old, v_old = got["former"]
        row = {"former_s": t_old, "former_cpu_s": c_old, "value": v_old, "new": {}}
        print(f"{name}: former {t_old:.3f} s wall, {c_old:.3f} s CPU")
        for w in workers:
            t_new, c_new, v_new = got[w]
            diff = abs(v_new - v_old)
            row["new"][w] = {"s": t_new, "cpu_s": c_new, "ratio": t_old / t_new,
                             "cpu_ratio": c_old / c_new, "abs_diff": diff}  # fmt: skip
            print(f"  {w} thread(s): {t_new:.3f} s wall ({t_old / t_new:.2f}x faster), "
                  f"{c_new:.3f} s CPU ({c_old / c_new:.2f}x less), |diff| {diff:.1e}")  # fmt: skip
            if diff > 1e-12:
                print(f"  DIFFERENCE above 1e-12: {v_new!r} vs {v_old!r}")
                return 1
        out["metrics"][name] = row
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
