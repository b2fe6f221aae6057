"""Original versus decoded holograms, as the CTC objective test compares them.

The original is rendered at the CTC viewpoints (clip limits from its first view); every
decoded hologram is rendered at the same viewpoints with the ORIGINAL's limits and rated
per view and colour (PSNR, SSIM, VIFp); the hologram-plane SNR and SSIM are computed on
the fields. Means over views are taken per colour (never across colours). With rates,
the rate-distortion curves per codec and the Bjontegaard deltas against an anchor follow
(docs/ctc.md, "Compare").
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hol2lfd_qt.ctc import metrics as M
from hol2lfd_qt.ctc.bd import bd_tables
from hol2lfd_qt.ctc.files import load_field
from hol2lfd_qt.ctc.holograms import Viewpoint
from hol2lfd_qt.ctc.probe import check_inputs
from hol2lfd_qt.ctc.render import RenderResult, check_supported, render_views
from hol2lfd_qt.errors import HologramFileError, ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.progress import CancelToken, Progress, check, relay

VIEW_METRICS = ("psnr", "ssim", "vifp")
HOLO_METRICS = ("snr_hol", "ssim_hol", "ussim_hol")
#: Binary holograms (boolean, or fewer than 3 distinct values) also get ``hamming_hol``;
#: their SSIM metrics are NaN, as the CTC computes only the Hamming distance for them.
BINARY_METRIC = "hamming_hol"


def colour_names(n: int) -> list[str]:
    return ["R", "G", "B"] if n == 3 else ["Y"] if n == 1 else [f"c{i}" for i in range(n)]


@dataclass(frozen=True)
class Decoded:
    """One decoded hologram to rate: a label, its codec, its rate (bits per complex
    pixel, summed over colours; ``None`` when unknown) and a loader (called once, when
    its turn comes, so only one decoded field is in memory at a time)."""

    label: str
    load: Callable[[], Hologram]
    rate_bpp: float | None = None
    codec: str = "decoded"
    #: Each colour's own rate (bits per pixel of that channel), when known; the CTC's
    #: per-colour curves use them. ``rate_bpp`` is then their sum.
    colour_rates_bpp: tuple[float, ...] | None = None


@dataclass(eq=False)
class DecodedResult:
    """The ratings of one decoded hologram: per view and colour (``views[i][metric][c]``),
    their means over views per colour, the hologram-plane metrics per colour, and the
    rendered views when they were kept."""

    label: str
    codec: str
    rate_bpp: float | None
    views: list[dict[str, list[float]]]
    mean: dict[str, list[float]]
    hologram: dict[str, list[float]]
    render: RenderResult | None = None
    colour_rates_bpp: tuple[float, ...] | None = None
    #: Its codec's BD-PSNR (dB) and BD-rate (%) per colour against the first codec
    #: (:func:`annotate_bd`; ``None`` for the first codec or without rates).
    bd: dict | None = None


@dataclass(eq=False)
class Comparison:
    """Everything ``ctc compare`` measured."""

    config: str
    colours: list[str]
    viewpoints: list[Viewpoint]
    clip: tuple[float, float]
    decoded: list[DecodedResult] = field(default_factory=list)
    original: RenderResult | None = None
    #: The views NRSH would drop (aperture outside the hologram), with the reason.
    skipped: list = field(default_factory=list)

    def curves(self, codec: str | None = None) -> dict[str, dict]:
        """Per codec: rates (sorted by the total), per metric and colour the means along
        them, each colour's own rates (``rates_bpp_colour``, ``None`` unless every point
        has them), and per view the view metrics (``views[metric][view][colour]``)."""
        out: dict[str, list] = {}
        for d in self.decoded:
            if d.rate_bpp is None or (codec is not None and d.codec != codec):
                continue
            out.setdefault(d.codec, []).append(d)
        nc = len(self.colours)
        curves = {}
        for name, items in out.items():
            items.sort(key=lambda d: d.rate_bpp)
            c: dict = {"rates_bpp": [d.rate_bpp for d in items]}
            for m in VIEW_METRICS:
                c[m] = [[d.mean[m][k] for d in items] for k in range(nc)]
            for m in HOLO_METRICS:
                c[m] = [[d.hologram[m][k] for d in items] for k in range(nc)]
            if all(BINARY_METRIC in d.hologram for d in items):
                c[BINARY_METRIC] = [
                    [d.hologram[BINARY_METRIC][k] for d in items] for k in range(nc)
                ]
            per = [d.colour_rates_bpp for d in items]
            c["rates_bpp_colour"] = (
                [[p[k] for p in per] for k in range(nc)]
                if all(p is not None for p in per)
                else None
            )
            c["view_labels"] = [v.label() for v in self.viewpoints]
            c["views"] = {
                m: [[[d.views[i][m][k] for d in items] for k in range(nc)]
                    for i in range(len(self.viewpoints))]
                for m in VIEW_METRICS
            }  # fmt: skip
            curves[name] = c
        return curves

    def to_dict(self) -> dict:
        return {
            "format": 1,
            "config": self.config,
            "colours": self.colours,
            "clip": list(self.clip),
            "viewpoints": [_vp_dict(v) for v in self.viewpoints],
            "decoded": [
                {
                    "label": d.label,
                    "codec": d.codec,
                    "rate_bpp": d.rate_bpp,
                    "rates_bpp_colour": (
                        None if d.colour_rates_bpp is None else list(d.colour_rates_bpp)
                    ),
                    "views": d.views,
                    "mean": d.mean,
                    "hologram": d.hologram,
                }
                for d in self.decoded
            ],
            "curves": self.curves(),
        }

    def to_json(self) -> str:
        return json.dumps(_finite(self.to_dict()), indent=2) + "\n"

    def to_csv(self) -> str:
        """One row per decoded hologram, view and colour, then a ``mean`` row per
        decoded hologram and colour (the CTC's extra last row); the hologram-plane
        metrics are repeated on each row of their colour (``hamming_hol`` empty unless
        the holograms are binary)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(
            ["decoded", "codec", "rate_bpp", "view", "distance_m", "h_pos", "v_pos",
             "aperture", "colour", "psnr_db", "ssim", "vifp", "snr_hol_db", "ssim_hol",
             "ussim_hol", "hamming_hol"]
        )  # fmt: skip
        for d in self.decoded:
            for k, col in enumerate(self.colours):
                hol = [_fmt(d.hologram[m][k]) for m in HOLO_METRICS]
                ham = d.hologram.get(BINARY_METRIC)
                hol.append("" if ham is None else str(ham[k]))
                rate = "" if d.rate_bpp is None else f"{d.rate_bpp:g}"
                for i, (vp, v) in enumerate(zip(self.viewpoints, d.views, strict=True)):
                    ap = "x".join(str(a) for a in vp.aperture)
                    w.writerow(
                        [d.label, d.codec, rate, i, f"{vp.distance_m:g}", f"{vp.h_pos:g}",
                         f"{vp.v_pos:g}", ap, col] + [_fmt(v[m][k]) for m in VIEW_METRICS]
                        + hol
                    )  # fmt: skip
                w.writerow(
                    [d.label, d.codec, rate, "mean", "", "", "", "", col]
                    + [_fmt(d.mean[m][k]) for m in VIEW_METRICS]
                    + hol
                )
        return buf.getvalue()


def _vp_dict(v: Viewpoint) -> dict:
    return {
        "distance_m": v.distance_m,
        "h_pos": v.h_pos,
        "v_pos": v.v_pos,
        "aperture": list(v.aperture),
    }


def _fmt(x: float) -> str:
    return "inf" if x == math.inf else "nan" if x != x else f"{x:.6f}"


def _finite(obj):
    """JSON without Infinity/NaN tokens: inf → "inf", nan → None."""
    if isinstance(obj, float):
        return (
            "inf"
            if obj == math.inf
            else "-inf"
            if obj == -math.inf
            else None
            if obj != obj
            else obj
        )
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def _relay(gen, stage: str, base: int, total: int, label: str):
    """Run a render generator, re-labelling its events into one job-wide count."""

    def event(ev):
        if ev.stage in ("fft", "view"):
            return Progress(stage, base + ev.done, total, f"{label}: {ev.message}", ev.payload)
        return None

    return relay(gen, event)


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def hologram_metrics(original: np.ndarray, decoded: np.ndarray) -> dict[str, list]:
    """The CTC's hologram-plane metrics per colour (``rateDistMetrics_Hol_PL``): SNR
    always; for binary holograms the Hamming distance (SSIMs NaN), else the SSIM of the
    real/imaginary parts and the uSSIM."""
    out: dict[str, list] = {"snr_hol": M.snr_hologram(original, decoded)}
    nc = original.shape[2] if original.ndim == 3 else 1
    if M.is_binary(original) and M.is_binary(decoded):
        out["ssim_hol"] = out["ussim_hol"] = [math.nan] * nc
        out[BINARY_METRIC] = M.hamming_hologram(original, decoded)
    else:
        out["ssim_hol"] = M.ssim_hologram(original, decoded)
        out["ussim_hol"] = M.ussim_hologram(original, decoded)
    return out


def rate_decoded(
    original: Hologram,
    ref_views: RenderResult,
    item: Decoded,
    config: NRSHConfig,
    viewpoints: list[Viewpoint],
    *,
    base: int,
    total: int,
    keep_images: bool,
    cancel: CancelToken | None,
    sink: Callable | None = None,
):
    """Render and rate one decoded hologram (generator; returns a DecodedResult).

    The views are rendered one at a time with the original's clip limits, rated and
    handed to ``sink(label, RenderedView)`` (when given), so only one decoded view is in
    memory unless ``keep_images``."""
    holo = item.load()
    if holo.field.shape != original.field.shape:
        raise ParameterError(
            f"{item.label}: shape {holo.field.shape} differs from the original's "
            f"{original.field.shape}",
            field="decoded",
        )
    hol = hologram_metrics(original.field, holo.field)
    check(cancel)
    per_view, kept = [], []
    for i, (vp, ref) in enumerate(zip(viewpoints, ref_views.views, strict=True)):
        one = yield from _relay(
            render_views(holo, config, [vp], clip=ref_views.clip, cancel=cancel),
            "decoded",
            base + i,
            total,
            item.label,
        )
        rv = one.views[0]
        check(cancel)
        per_view.append(M.image_metrics(ref.image, rv.image))
        if sink is not None:
            sink(item.label, rv)
        if keep_images:
            kept.append(rv)
        del one, rv
    del holo
    nc = original.channels
    mean = {m: [_mean([v[m][k] for v in per_view]) for k in range(nc)] for m in VIEW_METRICS}
    render = RenderResult(kept, ref_views.clip) if keep_images else None
    return DecodedResult(
        item.label, item.codec, item.rate_bpp, per_view, mean, hol, render, item.colour_rates_bpp
    )


def check_rates(decoded: list[Decoded]) -> None:
    """Refuse two decoded holograms of one codec at the same rate (their RD curve would
    not be a curve).

    Parameters
    ----------
    decoded : list of Decoded

    Raises
    ------
    ParameterError
        Naming the codec, the rate and the two labels.
    """
    seen: dict[tuple[str, float], str] = {}
    for d in decoded:
        if d.rate_bpp is None:
            continue
        key = (d.codec, float(d.rate_bpp))
        if key in seen:
            raise ParameterError(
                f"{seen[key]} and {d.label} are both codec {d.codec!r} at {d.rate_bpp:g} bpp; "
                "give each series its own codec name",
                field="codec",
            )
        seen[key] = d.label


def compare(
    original: Hologram,
    decoded: list[Decoded],
    config: NRSHConfig,
    viewpoints: list[Viewpoint],
    *,
    keep_images: bool = False,
    cancel: CancelToken | None = None,
    sink: Callable | None = None,
    partial: list | None = None,
):
    """Rate each decoded hologram against the original (a generator; ``drive`` it).

    Parameters
    ----------
    original : Hologram
        The ground truth, complex64 (H, W, C).
    decoded : list of Decoded
        Loaded one at a time; each must have the original's shape.
    config : NRSHConfig
    viewpoints : list of Viewpoint
        The views to render (the objective test's, in NRSH's order).
    keep_images : bool
        Keep the rendered uint16 views in the result (for display; memory!).
    sink : callable, optional
        ``sink(label, RenderedView)`` for every view as it is rendered (label ``None``
        for the original's): ``--save-views`` writes them there.
    partial : list, optional
        Gets the Comparison as soon as it exists (what was rated before a failure).

    Yields
    ------
    Progress
        "original" and "decoded" events (payload: the RenderedView just finished).

    Returns
    -------
    Comparison (each decoded result's ``bd`` set by :func:`annotate_bd`)

    Raises
    ------
    ParameterError
        A decoded hologram's shape differs from the original's; two of one codec at one
        rate (:func:`check_rates`).
    ApertureOutOfBounds
        No view fits in the hologram.
    """
    check_rates(decoded)
    n_views = len(viewpoints)
    total = n_views * (1 + len(decoded))
    ref = yield from _relay(
        render_views(original, config, viewpoints, cancel=cancel), "original", 0, total, "original"
    )
    vps = [rv.viewpoint for rv in ref.views]
    out = Comparison(
        config.name, colour_names(original.channels), vps, ref.clip, skipped=list(ref.skipped)
    )
    out.original = ref if keep_images else None
    if partial is not None:
        partial.append(out)
    if sink is not None:
        for rv in ref.views:
            sink(None, rv)
    for i, item in enumerate(decoded):
        check(cancel)
        res = yield from rate_decoded(
            original,
            ref,
            item,
            config,
            vps,
            base=n_views * (i + 1),
            total=total,
            keep_images=keep_images,
            cancel=cancel,
            sink=sink,
        )
        out.decoded.append(res)
    annotate_bd(out)
    return out


def annotate_bd(res: Comparison) -> None:
    """Set each decoded result's ``bd``: its codec's BD-PSNR and BD-rate of the
    mean-over-views PSNR per colour against the first codec (what the Compare page
    shows; ``ctc compare`` writes the full tables), ``None`` where refused."""

    curves = res.curves()
    names = list(curves)
    for name in names[1:]:
        rows = {r["colour"]: r for r in bd_tables(curves[names[0]], curves[name], res.colours,
                                                   metrics=("psnr",))["mean"]}  # fmt: skip
        bd = {
            "anchor": names[0],
            "psnr_db": [rows[c]["bd"] if c in rows else None for c in res.colours],
            "rate_percent": [
                rows[c]["bd_rate_percent"] if c in rows else None for c in res.colours
            ],
        }
        for d in res.decoded:
            if d.codec == name and d.rate_bpp is not None:
                d.bd = bd


def bd_table(anchor: dict, test: dict, colours: list[str], *, metrics=None) -> list[dict]:
    """Bjontegaard deltas (test minus anchor) of the mean-over-views curves per metric and
    colour of two curves from :meth:`Comparison.curves` (:func:`hol2lfd_qt.ctc.bd.bd_tables`
    gives the per-view table and the reasons of the refused entries too); entries where
    neither delta could be computed are left out."""

    return bd_tables(anchor, test, colours, metrics=metrics)["mean"]


def load_curves(path: str | Path) -> dict[str, dict]:
    """The curves stored in a ``ctc compare --json`` file (to use as the anchor)."""

    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
        curves = doc["curves"]
        if not isinstance(curves, dict) or not all("rates_bpp" in c for c in curves.values()):
            raise ValueError("no rate curves")
    except FileNotFoundError:
        raise HologramFileError(f"{p}: file not found", p) from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise HologramFileError(
            f"{p}: field 'curves': not a ctc compare result ({err})", p
        ) from None
    return curves


def compare_files(
    ctc,
    original: str | Path,
    decoded: list[tuple[str | Path, float | None, str]],
    *,
    subjective: bool = False,
    variable: str | None = None,
    keep_images: bool = True,
    cancel: CancelToken | None = None,
):
    """:func:`compare` from files (a generator; ``drive`` it): every file's header is
    checked first (:func:`hol2lfd_qt.ctc.probe.check_inputs`), the original is loaded
    ("load" event), each decoded file ``(path, rate_bpp, codec)`` when its turn comes.
    The views are the CTC hologram's objective views (or subjective ones).

    Raises
    ------
    HologramFileError, ParameterError, ApertureOutOfBounds, Cancelled
    """
    check_supported(ctc)
    if not decoded:
        raise ParameterError("no decoded hologram to compare", field="decoded")
    views = ctc.subjective_views() if subjective else ctc.objective_views()
    items = [
        Decoded(
            Path(p).name,
            lambda p=p: load_field(p, ctc.config, variable=variable),
            rate,
            codec or "decoded",
        )
        for p, rate, codec in decoded
    ]
    check_rates(items)

    check_inputs(Path(original), [Path(p) for p, _r, _c in decoded], ctc.config, variable=variable)
    yield Progress("load", 0, 1, f"reading {Path(original).name}")
    holo = load_field(original, ctc.config, variable=variable)
    check(cancel)
    return (
        yield from compare(holo, items, ctc.config, views, keep_images=keep_images, cancel=cancel)
    )
