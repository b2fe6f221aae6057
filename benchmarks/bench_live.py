"""Live quilt timings: from a parameter change to the first (coarse) quilt shown and to the
full quilt shown on the mock HoloPlay Service, both view models, ten changes in a row.

The 2048² demo hologram (``hol2lfd_qt.synth``, cached as the ``demo`` preset's files),
its 48-view (8 × 6) Portrait sweep. For each view model: the first parameter set (the
engine's preparation included), then ten changes of the angles and the aperture, each
waited for before the next (the orthographic engine is kept); one distance change
(a new engine). Perspective twice: exact (the engine kept but its sizes forgotten at
each angle change, so every full quilt is the batch's bytes; the default) and with the
engine kept as it is (``exact=False``).
"before": the same quilt through ``run_recipe`` with the display (the
Run + Send path: each view fitted, the quilt deflated as PNG by the transport).

Run: ``.venv/bin/python benchmarks/bench_live.py [--size 2048] [--changes 10]
[--profile]``. Absolute figures depend on the machine (and on what else runs on it);
compare within one run.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time


def _changes(n: int) -> list[str]:
    """Angle and aperture changes only (the engine is kept)."""
    out = []
    for k in range(n):
        if k % 2 == 0:
            half = 20.0 - 0.5 * (k + 1)
            out.append(f"h_range_deg=-{half:g},{half:g}")
        else:
            out.append(f"aperture_deg={6.0 - 0.25 * k:g}")
    return out


def _session_figures(session, changes, view: str) -> dict:
    first, full, parts = [], [], []
    start = session.change(f"view={view}")
    ev = session.wait(start, timeout=600)
    prep = {e.kind: e.seconds for e in ev}
    for line in changes:
        evs = session.wait(session.change(line), timeout=600)
        kinds = {e.kind: e.seconds for e in evs}
        if "full" not in kinds:
            raise SystemExit(f"{line}: {[(e.kind, e.message) for e in evs]}")
        first.append(kinds.get("coarse", kinds["full"]))
        full.append(kinds["full"])
        parts.append(next(e for e in evs if e.kind == "full").quilt.timings)
    evs = session.wait(session.change("distance_m=0.0009"), timeout=600)
    dist = {e.kind: e.seconds for e in evs}
    session.wait(session.change("distance_m=0.00085"), timeout=600)
    return {"prep": prep, "first": first, "full": full, "distance": dist, "parts": parts}


def _before(recipe, hologram, display, repeat: int) -> list[float]:
    from hol2lfd_qt.app.pipeline import run_recipe
    from hol2lfd_qt.progress import drive

    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        drive(run_recipe(recipe, hologram=hologram, display=display, write_quilt=False))
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=2048)
    parser.add_argument("--changes", type=int, default=10)
    parser.add_argument("--before", type=int, default=1, help="runs of the Run + Send path")
    parser.add_argument("--profile", action="store_true", help="cProfile one full change")
    args = parser.parse_args()

    from hol2lfd_qt.app.live import LiveSession
    from hol2lfd_qt.app.loading import read_hologram
    from hol2lfd_qt.app.parse import recipe_from_dict
    from hol2lfd_qt.app.synth import demo_files
    from hol2lfd_qt.lgp.mock import MockService
    from hol2lfd_qt.lgp.service import ServiceDisplay
    from hol2lfd_qt.optics.kernels.backend import workers

    real, imag, cfg = demo_files(args.size)
    recipe = recipe_from_dict({"preset": "demo"})
    recipe = recipe.replace(real=real, imag=imag)
    t0 = time.perf_counter()
    holo = read_hologram(real, imag, recipe.config, name=recipe.hologram_name)
    print(
        f"{holo.name}: {holo.shape[1]}×{holo.shape[0]}×{holo.channels}, read in "
        f"{time.perf_counter() - t0:.1f} s; {recipe.n_views} views, {workers()} workers"
    )
    with MockService() as mock, ServiceDisplay(mock.address) as display:
        for view in ("perspective", "orthographic"):
            r = recipe.with_sweep(view=view)
            before = _before(r, holo, display, args.before)
            if not before:
                continue
            print(
                f"{view:12s} before (Run + Send, PNG deflated): "
                + ", ".join(f"{t:.2f} s" for t in before)
                + f" ({min(before) / r.n_views:.3f} s per view)"
            )
        for view, exact in (("perspective", True), ("perspective", False), ("orthographic", True)):
            with LiveSession(recipe, display, hologram=holo, exact=exact) as s:
                label = view if exact else f"{view} (engine kept, not exact)"
                fig = _session_figures(s, _changes(args.changes), view)
                first, full = fig["first"], fig["full"]
                print(
                    f"{label:12s} live: first change (engine prepared) coarse "
                    f"{fig['prep'].get('coarse', 0):.2f} s, full {fig['prep'].get('full', 0):.2f} s"
                )
                print(
                    f"{label:12s} live, {len(full)} changes: first quilt median "
                    f"{statistics.median(first):.2f} s (max {max(first):.2f}), full median "
                    f"{statistics.median(full):.2f} s (max {max(full):.2f}), "
                    f"{statistics.median(full) / recipe.n_views:.3f} s per view"
                )
                med = {k: statistics.median(t[k] for t in fig["parts"]) for k in fig["parts"][0]}
                print(
                    f"{label:12s} live, where a full quilt's time goes (medians): "
                    + ", ".join(f"{k[:-2]} {v:.2f} s" for k, v in med.items())
                    + " (fit runs in the tile thread, overlapping the engine)"
                )
                d = fig["distance"]
                print(
                    f"{label:12s} live, a distance change (new engine): coarse "
                    f"{d.get('coarse', 0):.2f} s, full {d.get('full', 0):.2f} s"
                )
                if args.profile:
                    prof = cProfile.Profile()
                    prof.enable()
                    s.wait(s.change("h_range_deg=-18,18"), timeout=600)
                    prof.disable()
                    pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


if __name__ == "__main__":
    main()
