"""Virtual-lens look-around step, before and after the prepared lens, measured in one run.

A 2048-high Portrait quilt (8 × 6 views, 3360 × 3360, each tile a different picture) is
interleaved into the 1536 × 2048 native image (Portrait calibration), then one look-around
step (one viewing angle) is timed three ways:

- ``reference``: :func:`virtual_lens_view_reference`, the lens computed from scratch (what
  the Quilt page did at every step before);
- ``prepared, full``: :meth:`LensModel.view` at panel resolution (what
  :func:`virtual_lens_view` now does once its model is prepared);
- ``prepared, side 1024``: :meth:`LensModel.view` sampling every 2nd row and column, the
  1024-pixel picture the Quilt page keeps (``gui.display_jobs.LENS_SIDE``).

and every view's look-around picture, as the Quilt page makes them once per quilt
(``gui.display_jobs.lens_views``: before, 48 reference steps). The one-time preparation (:func:`prepare_lens`) is timed too, and every result is checked
equal to the reference's. ``--gui`` instead drives the Quilt page (offscreen Qt): the
quilt is added to the session, then the look-around slider is moved and the page's own
``lens_step_s`` (slider step to picture shown) is read, while and after the page makes its
48 pictures. Run: ``.venv/bin/python benchmarks/bench_lens.py [--repeat N] [--gui]``.
Absolute figures depend on the machine (and on what else runs on it): compare within one
run.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def timed(fn, repeat):
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, statistics.median(times), min(times)


def portrait_quilt():
    """A 3360² Portrait quilt (8 × 6) whose tiles differ (ramps shifted per view)."""
    from hol2lfd_qt.lgp.calibration import Calibration
    from hol2lfd_qt.quilt import QuiltLayout, tile_origin

    cal = Calibration.portrait_mock()
    layout = QuiltLayout(8, 6, 3360, 3360, quilt_aspect=cal.aspect)
    quilt = np.zeros((layout.height, layout.width, 3), np.uint8)
    yy, xx = np.mgrid[: layout.tile_height, : layout.tile_width]
    for i in range(layout.n_views):
        x, y = tile_origin(i, layout)
        tile = np.stack([(xx + 5 * i) % 256, (yy + 3 * i) % 256, (xx + yy) // 4 % 256], -1)
        quilt[y : y + layout.tile_height, x : x + layout.tile_width] = tile
    return cal, layout, quilt


def portrait_native():
    """The native image of :func:`portrait_quilt` (Portrait calibration)."""
    from hol2lfd_qt.quilt import native_image

    cal, layout, quilt = portrait_quilt()
    return cal, layout, native_image(quilt, layout, cal)


def gui_figures() -> None:
    """The Quilt page's own step times (offscreen Qt)."""
    import os

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtWidgets import QApplication

    from hol2lfd_qt.gui.main_window import MainWindow
    from hol2lfd_qt.gui.models import QuiltItem

    app = QApplication.instance() or QApplication([])

    def spin(cond, limit):
        t0 = time.perf_counter()
        while not cond() and time.perf_counter() - t0 < limit:
            app.processEvents()
            time.sleep(0.002)
        return time.perf_counter() - t0

    _, layout, quilt = portrait_quilt()
    win = MainWindow()
    win.show()
    win.show_page("quilt")
    page = win.pages["quilt"]
    win.model.add_quilt(QuiltItem("bench", "sweep", quilt, layout))
    first = spin(lambda: page.lens_image is not None, 300)
    print(f"first picture after the quilt is selected: {first:.2f} s")
    steps = []
    for value in (35, -60, 120, -150):  # tenths of a degree, four different views
        shown = page.lens_renders
        page.lens_slider.setValue(value)
        spin(lambda s=shown: page.lens_renders > s, 120)
        steps.append(page.lens_step_s)
    made = len(page.lens_cache)
    print(f"steps while the pictures are made ({made} of 48 made): "
          + ", ".join(f"{s:.3f}" for s in steps) + " s")  # fmt: skip
    rest = spin(lambda: len(page.lens_cache) == layout.n_views, 600)
    print(f"all {layout.n_views} pictures made {rest:.1f} s later")
    win.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--gui", action="store_true", help="time the Quilt page instead")
    args = parser.parse_args()
    if args.gui:
        gui_figures()  # runs on a checkout without the prepared lens too (before/after)
        return
    from hol2lfd_qt.quilt.lens import LensModel, view_angle_deg, virtual_lens_view_reference

    cal, layout, native = portrait_native()
    n = layout.n_views
    print(f"panel {cal.screen_w} × {cal.screen_h}, quilt {layout.width}², {n} views")
    alphas = [view_angle_deg(k, view_cone_deg=cal.view_cone_deg, n_views=n) for k in (5, 29)]
    ref, med, low = timed(lambda: virtual_lens_view_reference(native, cal, n, alphas[1]), 1)
    print(f"reference step          median {med:7.3f} s  min {low:7.3f} s")
    for label, step in (("full", 1), ("side 1024", 2)):
        model, med, low = timed(lambda s=step: LensModel(cal, n, step=s), 1)
        print(f"prepare, {label:<14} median {med:7.3f} s  min {low:7.3f} s")
        got, med, low = timed(lambda m=model: m.view(native, alphas[1]), args.repeat)
        assert np.array_equal(got, ref[::step, ::step]), "prepared lens differs"
        print(f"prepared step, {label:<9} median {med:7.3f} s  min {low:7.3f} s")
        _, med, low = timed(lambda m=model: m.view(native, alphas[0]), args.repeat)
        print(f"  (another angle)       median {med:7.3f} s  min {low:7.3f} s")
    every_view(native, cal, n)


def every_view(native, cal, n) -> None:
    """All n pictures the Quilt page keeps, through display_jobs (prepared lens)."""
    from hol2lfd_qt.gui import display_jobs
    from hol2lfd_qt.quilt.lens import _cached_lens

    _cached_lens.cache_clear()  # the preparation counts
    t0 = time.perf_counter()
    pictures = [ev.payload[1] for ev in display_jobs.lens_views(native, cal, n)]
    elapsed = time.perf_counter() - t0
    print(f"every view's picture ({len(pictures)}, side {display_jobs.LENS_SIDE}): {elapsed:.2f} s")


if __name__ == "__main__":
    main()
