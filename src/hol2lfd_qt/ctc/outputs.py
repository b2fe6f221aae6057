"""What ``ctc compare`` writes and prints (docs/ctc.md, "Compare"): the views streamed to
disk as they are rendered, the Bjontegaard tables (JSON, CSV, terminal), the summary.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from hol2lfd_qt.ctc.bd import bd_tables
from hol2lfd_qt.ctc.render import VIEWS_JSON, RenderedView
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.png import write_png


class ViewWriter:
    """The ``--save-views`` sink of :func:`hol2lfd_qt.ctc.compare.compare`: each view is
    written as a 16-bit PNG when it is rendered (``<out>/GT/<cfg>/`` for the original,
    ``<out>/<decoded stem>/<cfg>/`` for each decoded file), nothing is kept but its name
    and viewpoint; :meth:`finish` writes each folder's ``ctc_views.json``. The files are
    those :func:`hol2lfd_qt.ctc.render.write_views` writes."""

    def __init__(self, config: NRSHConfig, out_dir: Path, original_name: str):
        self.config = config
        self.out_dir = Path(out_dir)
        self.original_name = original_name
        self.written: dict[str | None, list[tuple[str, RenderedView]]] = {}

    def folder(self, label: str | None) -> Path:
        sub = "GT" if label is None else Path(label).stem
        return self.out_dir / sub / self.config.name

    def __call__(self, label: str | None, rv: RenderedView) -> None:
        folder = self.folder(label)
        folder.mkdir(parents=True, exist_ok=True)
        img = rv.image[:, :, 0] if rv.image.shape[2] == 1 else rv.image
        path = write_png(folder / f"{rv.stem}.png", img, fast=True)
        # keep the viewpoint and the name only (a view without its pixels)
        self.written.setdefault(label, []).append((path.name, rv.viewpoint))

    def finish(self, clip: tuple[float, float], skipped_original=()) -> None:
        """Write ``ctc_views.json`` beside the views of every hologram written."""

        for label, views in self.written.items():
            skipped = skipped_original if label is None else ()
            doc = {
                "format": 1,
                "config": self.config.name,
                "source": self.original_name if label is None else label,
                "clip": list(clip),
                "views": [
                    {
                        "file": name,
                        "distance_m": vp.distance_m,
                        "h_pos": vp.h_pos,
                        "v_pos": vp.v_pos,
                        "aperture": list(vp.aperture),
                    }
                    for name, vp in views
                ],
                "skipped": [{"view": vp.label(), "reason": r} for vp, r in skipped],
            }
            write_text(self.folder(label) / VIEWS_JSON, json.dumps(doc, indent=2) + "\n")


def bd_report(res, anchor_curves: dict | None) -> dict:
    """The Bjontegaard tables of a Comparison: every codec against every anchor curve
    (``--anchor``), else every further codec against the first. Keys: ``bd`` (the
    mean-over-views curves and the hologram-plane SNR), ``bd_views`` (per view and
    colour), ``bd_views_summary``, ``bd_refused``; each row names its anchor and test."""

    curves = res.curves()
    names = list(curves)
    if anchor_curves:
        pairs = [(a, ac, t, curves[t]) for a, ac in anchor_curves.items() for t in names]
    elif len(names) > 1:
        pairs = [(names[0], curves[names[0]], t, curves[t]) for t in names[1:]]
    else:
        pairs = []
    out: dict[str, list] = {"bd": [], "bd_views": [], "bd_views_summary": [], "bd_refused": []}
    for a, ac, t, tc in pairs:
        tab = bd_tables(ac, tc, res.colours)
        for key, rows in (("bd", tab["mean"]), ("bd_views", tab["views"]),
                          ("bd_views_summary", tab["views_summary"]),
                          ("bd_refused", tab["refused"])):  # fmt: skip
            out[key] += [{"anchor": a, "test": t, **r} for r in rows]
    return out


def _num(x, spec: str) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    return "inf" if x == math.inf else "-inf" if x == -math.inf else format(x, spec)


def bd_csv(report: dict) -> str:
    """The Bjontegaard tables as CSV: one row per anchor, test, metric, view and colour
    (``view`` = the index, ``mean-curve`` for the fit of the mean-over-views curves,
    ``hologram`` for the hologram-plane SNR, ``mean`` / ``min`` / ``max`` over the views),
    then one row per refused delta with its reason."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["anchor", "test", "metric", "view", "colour", "rate_axis", "bd",
                "bd_rate_percent", "fit", "refused"])  # fmt: skip
    for r in report["bd_views"]:
        w.writerow([r["anchor"], r["test"], r["metric"], r["view"], r["colour"], r["rate_axis"],
                    _num(r["bd"], ".6f"), _num(r["bd_rate_percent"], ".4f"), r["fit"], ""])  # fmt: skip
    for s in report["bd_views_summary"]:
        for stat in ("mean", "min", "max"):
            w.writerow([s["anchor"], s["test"], s["metric"], stat, s["colour"], "", _num(s[f"bd_{stat}"], ".6f"),
                        _num(s[f"bd_rate_percent_{stat}"], ".4f"), "", ""])  # fmt: skip
    for r in report["bd"]:
        view = "hologram" if r["metric"].endswith("_hol") else "mean-curve"
        w.writerow([r["anchor"], r["test"], r["metric"], view, r["colour"], r["rate_axis"],
                    _num(r["bd"], ".6f"), _num(r["bd_rate_percent"], ".4f"), r["fit"], ""])  # fmt: skip
    for r in report["bd_refused"]:
        w.writerow([r["anchor"], r["test"], r["metric"], r.get("view", ""), r["colour"], "",
                    "", "", "", f"{r['what']}: {r['reason']}"])  # fmt: skip
    return buf.getvalue()


def summary_lines(res, report: dict) -> list[str]:
    """The terminal summary: means per colour, hologram-plane metrics, BD (both deltas,
    how the curves were fitted, what was refused and why) and the per-view BD-PSNR."""
    lines = []
    for d in res.decoded:
        rate = f"{d.rate_bpp:g} bpp" if d.rate_bpp is not None else "rate ?"
        if d.colour_rates_bpp is not None:
            rate += " (" + " + ".join(f"{r:g}" for r in d.colour_rates_bpp) + ")"
        lines.append(f"{d.label} ({d.codec}, {rate}):")
        for k, col in enumerate(res.colours):
            h = d.hologram
            tail = (f"Hamming {h['hamming_hol'][k]}" if "hamming_hol" in h
                    else f"SSIM {h['ssim_hol'][k]:.5f}  uSSIM {h['ussim_hol'][k]:.5f}")  # fmt: skip
            lines.append(f"  {col}: PSNR {d.mean['psnr'][k]:.3f} dB  SSIM {d.mean['ssim'][k]:.5f}  "
                         f"VIFp {d.mean['vifp'][k]:.5f}  | hologram SNR {h['snr_hol'][k]:.3f} dB  "
                         + tail)  # fmt: skip
    fits = sorted({b["fit"] for b in report["bd"] + report["bd_views"]})
    for f in fits:
        if f != "cubic":
            lines.append(f"note: BD fit: {f}")
    for b in report["bd"]:
        unit = " dB" if b["metric"] in ("psnr", "snr_hol") else ""
        rate = _num(b["bd_rate_percent"], "+.2f")
        lines.append(f"BD {b['metric']} {b['colour']}: {b['test']} vs {b['anchor']}: "
                     f"{_num(b['bd'], '+.4f') or 'refused'}{unit}, BD-rate "
                     f"{rate + ' %' if rate else 'refused'}")  # fmt: skip
    lines += _view_table(res, report)
    per_view: dict[tuple, int] = {}
    for r in report["bd_refused"]:
        if "view" in r:
            key = (r["anchor"], r["test"], r["what"], r["reason"])
            per_view[key] = per_view.get(key, 0) + 1
            continue
        lines.append(f"BD {r['what']} {r['metric']} {r['colour']}: {r['test']} vs "
                     f"{r['anchor']}: refused: {r['reason']}")  # fmt: skip
    for (a, t, what, reason), n in per_view.items():
        lines.append(f"BD {what} per view: {t} vs {a}: {n} entr{'y' if n == 1 else 'ies'} "
                     f"of the table refused: {reason}")  # fmt: skip
    return lines


def _view_table(res, report: dict) -> list[str]:
    rows = [r for r in report["bd_views"] if r["metric"] == "psnr"]
    if not rows:
        return []
    out = []
    pairs = list(dict.fromkeys((r["anchor"], r["test"]) for r in rows))
    for a, t in pairs:
        out.append(f"BD-PSNR [dB] / BD-rate [%] per view, {t} vs {a} (the CTC's table):")
        cells = {(r["view"], r["colour"]): r for r in rows if (r["anchor"], r["test"]) == (a, t)}
        out.append("  view  " + "  ".join(f"{c:>17}" for c in res.colours))
        for i, vp in enumerate(res.viewpoints):
            vals = []
            for c in res.colours:
                r = cells.get((i, c))
                vals.append(
                    f"{_num(r and r['bd'], '+.4f') or '-':>8} {_num(r and r['bd_rate_percent'], '+.2f') or '-':>8}"
                )
            out.append(f"  {i:4d}  " + "  ".join(vals) + f"   {vp.label()}")
        summ = {s["colour"]: s for s in report["bd_views_summary"]
                if (s["anchor"], s["test"], s["metric"]) == (a, t, "psnr")}  # fmt: skip
        for stat in ("mean", "min", "max"):
            vals = [f"{_num(summ[c][f'bd_{stat}'], '+.4f') or '-':>8} "
                    f"{_num(summ[c][f'bd_rate_percent_{stat}'], '+.2f') or '-':>8}"
                    for c in res.colours if c in summ]  # fmt: skip
            out.append(f"  {stat:>4}  " + "  ".join(vals))
    return out
