"""The parts of a live quilt that are not optics, before / after, in one run.

- tile fitting: one 2048 × 2048 colour view (float32, as the engine gives it) into the
  Portrait's 420 × 560 tile: in the calling thread (before) and one colour channel per
  thread (after; the same tile to the bit);
- quilt encoding: the 3360 × 3360 Portrait quilt (smooth, like real quilts) as Pillow's
  PNG at zlib level 6 (what ``save_quilt`` writes for the Bridge), Pillow level 1 (what
  the service got), libdeflate level 1 and stored PNG (the Bridge's fast files), and the
  raw 24-bit BMP (the service's fast path).

Run: ``.venv/bin/python benchmarks/bench_live_parts.py [--repeat N] [--size 2048]``.
Prints medians and ratios against the "before" line of each part; compare within a run.
"""

from __future__ import annotations

import argparse
import io
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def smooth_view(size: int) -> np.ndarray:
    yy, xx = np.mgrid[:size, :size].astype(np.float32) / size
    disc = ((xx - 0.4) ** 2 + (yy - 0.5) ** 2 < 0.05).astype(np.float32)
    return np.stack([0.5 + 0.4 * np.sin(9 * xx), 0.5 * disc + 0.3 * yy, 0.2 + 0.6 * xx * yy], -1)


def bench_fit(size: int, repeat: int) -> None:
    from hol2lfd_qt.quilt import QuiltLayout
    from hol2lfd_qt.quilt.assemble import ToneMap, _fit_tile, _fit_tile_serial

    layout, tone = QuiltLayout.portrait(), ToneMap(0.0, 1.0)
    view = smooth_view(size).astype(np.float32)
    assert np.array_equal(
        _fit_tile(view, layout, "letterbox", tone),
        _fit_tile_serial(view, layout, "letterbox", tone),
    )
    before = timed(lambda: _fit_tile_serial(view, layout, "letterbox", tone), repeat)
    after = timed(lambda: _fit_tile(view, layout, "letterbox", tone), repeat)
    print(f"fit_tile {size}² → 420×560, one thread     {before * 1e3:8.1f} ms   1.00")
    print(
        f"fit_tile {size}² → 420×560, channel threads {after * 1e3:8.1f} ms   {before / after:.2f}× faster"
    )


def bench_encode(repeat: int) -> None:
    from PIL import Image

    from hol2lfd_qt.lgp.interface import encode_quilt
    from hol2lfd_qt.quilt import QuiltLayout, save_quilt

    layout = QuiltLayout.portrait()
    quilt = (smooth_view(3360) * 255).astype(np.uint8)

    def pillow(level):
        buf = io.BytesIO()
        Image.fromarray(quilt).save(buf, format="PNG", compress_level=level)
        return buf.getvalue()

    with tempfile.TemporaryDirectory() as tmp:
        rows = [
            (
                "save_quilt (PNG 6 + sidecar + EXIF)",
                lambda: save_quilt(Path(tmp) / "q_qs8x6a0.75.png", quilt, layout),
            ),
            ("Pillow PNG level 6", lambda: pillow(6)),
            ("Pillow PNG level 1 (service)", lambda: encode_quilt(quilt, "png")),
            ("libdeflate-1 PNG", lambda: encode_quilt(quilt, "libdeflate-1")),
            ("stored PNG", lambda: encode_quilt(quilt, "stored")),
            ("BMP (raw pixels)", lambda: encode_quilt(quilt, "bmp")),
        ]
        base = None
        for name, fn in rows:
            t = timed(fn, repeat)
            base = base or t
            print(f"encode 3360² {name:38s} {t * 1e3:8.1f} ms   {base / t:6.2f}×")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--size", type=int, default=2048)
    args = ap.parse_args()
    bench_fit(args.size, args.repeat)
    bench_encode(args.repeat)


if __name__ == "__main__":
    main()
