"""Bjontegaard deltas as the CTC computes them (``bjontegaard2.m``; docs/ctc.md, "BD").

* :func:`bd_delta` — mode ``'dsnr'`` (BD-PSNR and the like): each curve's metric fitted by
  a polynomial in ln(rate), the difference of the exact integrals over the overlapping
  ln(rate) interval divided by its length; positive means curve 2 is better.
* :func:`bd_rate` — mode ``'rate'``: ln(rate) fitted against the metric, averaged over the
  overlapping metric interval, (e^Δ − 1)·100 %; negative means curve 2 needs less rate.

The fit is ALWAYS the CTC's cubic (``degree`` 3), whatever the number of points. With
four points or more it is the unique least-squares cubic. With fewer (the CTC's
subjective test has three rate points) the cubic is not unique — the CTC's own script
says so — and :func:`ctc_polyfit` picks the solution MATLAB's ``polyfit`` picks: the
*basic* least-squares solution of ``V\\y`` (QR with column pivoting, at most rank(V)
non-zero coefficients; MathWorks documents ``mldivide`` so). :func:`fit_note` says which
case a curve is in; nothing falls back to a lower degree.

:func:`bd_both` computes both deltas of one pair of curves and returns, instead of
raising, the reason each one was refused (fewer than two points, non-positive rates,
non-finite metrics, ranges that do not overlap).
"""

from __future__ import annotations

import math

import numpy as np

from hol2lfd_qt.errors import ParameterError

CTC_DEGREE = 3


def ctc_polyfit(x, y, degree: int = CTC_DEGREE) -> np.ndarray:
    """Polynomial coefficients (highest power first) of ``y`` against ``x``, as MATLAB's
    ``polyfit(x, y, degree)``: the least-squares fit when ``len(x) > degree``, else the
    basic solution (see the module docstring).

    Raises
    ------
    ParameterError
        A repeated ``x`` (for the BD-rate: a metric value reached at two rates), or a fit
        NumPy finds ill-conditioned; MATLAB would warn and return something, the tables
        say "refused" with this reason instead.
    """
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if np.unique(x).size < x.size:
        raise ParameterError(
            "a value repeats along the curve, so the other is not a function of it "
            f"({', '.join(f'{v:g}' for v in x)})",
            field="fit",
        )
    if x.size > degree:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.RankWarning)
            try:
                return np.polyfit(x, y, degree)
            except np.exceptions.RankWarning:
                raise ParameterError(
                    "the cubic is ill-conditioned (nearly equal values along the curve)",
                    field="fit",
                ) from None
    from scipy.linalg import qr, solve_triangular

    v = np.vander(x, degree + 1)
    q, r, perm = qr(v, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    tol = max(v.shape) * np.finfo(np.float64).eps * (diag[0] if diag.size else 0.0)
    rank = int(np.sum(diag > tol))
    p = np.zeros(degree + 1)
    if rank:
        p[perm[:rank]] = solve_triangular(r[:rank, :rank], q[:, :rank].T @ y)
    return p


def fit_note(n1: int, n2: int, degree: int = CTC_DEGREE) -> str:
    """How the two curves of ``n1`` and ``n2`` points are fitted, for the output."""
    n = min(n1, n2)
    if n > degree:
        return "cubic" if degree == 3 else f"degree {degree}"
    return (
        f"cubic through {n} points: not unique (the CTC's script warns so); "
        "MATLAB polyfit's basic solution, as the CTC computes it"
    )


def _curve(rate, metric, what: str) -> tuple[np.ndarray, np.ndarray]:
    r, d = np.asarray(rate, dtype=np.float64), np.asarray(metric, dtype=np.float64)
    if r.shape != d.shape or r.ndim != 1:
        raise ParameterError(
            f"expected matching 1-D rate and metric lists, got {r.shape} and {d.shape}", field=what
        )
    if r.size < 2:
        raise ParameterError(f"needs at least 2 rate points, has {r.size}", field=what)
    if not (np.all(r > 0) and np.all(np.isfinite(r))):
        raise ParameterError("rates must be positive and finite", field=what)
    if not np.all(np.isfinite(d)):
        raise ParameterError(
            "metric values must be finite (an identical copy gives inf)", field=what
        )
    return np.log(r), d


def _mean_between(p: np.ndarray, lo: float, hi: float) -> float:
    big = np.polyint(p)
    return (np.polyval(big, hi) - np.polyval(big, lo)) / (hi - lo)


def bd_delta(rate1, metric1, rate2, metric2, *, degree: int = CTC_DEGREE) -> float:
    """Bjontegaard delta of the metric (curve 2 minus curve 1, e.g. BD-PSNR in dB).

    Raises
    ------
    ParameterError
        Fewer than two points, non-positive rates, non-finite metrics, or rate ranges
        that do not overlap (the message gives both ranges).
    """
    x1, d1 = _curve(rate1, metric1, "rate1")
    x2, d2 = _curve(rate2, metric2, "rate2")
    lo, hi = max(x1.min(), x2.min()), min(x1.max(), x2.max())
    if not hi > lo:
        raise ParameterError(
            f"the two rate ranges do not overlap ({math.exp(x1.min()):g}..{math.exp(x1.max()):g}"
            f" and {math.exp(x2.min()):g}..{math.exp(x2.max()):g} bpp)",
            field="rates",
        )
    p1, p2 = ctc_polyfit(x1, d1, degree), ctc_polyfit(x2, d2, degree)
    return float(_mean_between(p2, lo, hi) - _mean_between(p1, lo, hi))


def bd_rate(rate1, metric1, rate2, metric2, *, degree: int = CTC_DEGREE) -> float:
    """Bjontegaard rate difference in percent (curve 2 against curve 1).

    Raises
    ------
    ParameterError
        As :func:`bd_delta`, for metric ranges that do not overlap.
    """
    x1, d1 = _curve(rate1, metric1, "rate1")
    x2, d2 = _curve(rate2, metric2, "rate2")
    lo, hi = max(d1.min(), d2.min()), min(d1.max(), d2.max())
    if not hi > lo:
        raise ParameterError(
            f"the two metric ranges do not overlap ({d1.min():g}..{d1.max():g} and "
            f"{d2.min():g}..{d2.max():g})",
            field="metrics",
        )
    p1, p2 = ctc_polyfit(d1, x1, degree), ctc_polyfit(d2, x2, degree)
    delta = _mean_between(p2, lo, hi) - _mean_between(p1, lo, hi)
    return float((math.exp(delta) - 1) * 100)


def bd_both(rate1, metric1, rate2, metric2, *, degree: int = CTC_DEGREE) -> dict:
    """Both deltas of one pair of curves: ``bd`` and ``bd_rate_percent`` (``None`` when
    refused, with the reason in ``refused_bd`` / ``refused_bd_rate``) and ``fit`` (how the
    curves were fitted, :func:`fit_note`)."""
    out: dict = {"fit": fit_note(len(rate1), len(rate2), degree)}
    for key, fn in (("bd", bd_delta), ("bd_rate_percent", bd_rate)):
        try:
            out[key] = fn(rate1, metric1, rate2, metric2, degree=degree)
        except (ParameterError, np.linalg.LinAlgError, ValueError) as err:
            out[key] = None
            out["refused_" + ("bd" if key == "bd" else "bd_rate")] = str(err)
    return out


# -- tables of two ctc compare curves ----------------------------------------------------

DEFAULT_METRICS = ("psnr", "ssim", "vifp", "snr_hol")
VIEW_METRICS = ("psnr", "ssim", "vifp")


def _rate_axis(anchor: dict, test: dict, k: int) -> tuple[list, list, str]:
    """Colour ``k``'s rates of both curves: each channel's own bpp when both curves have
    them (the CTC's), else the totals (equivalent when every colour gets the same share:
    a constant factor moves neither delta)."""
    ca, ct = anchor.get("rates_bpp_colour"), test.get("rates_bpp_colour")
    if ca and ct:
        return ca[k], ct[k], "colour"
    return anchor["rates_bpp"], test["rates_bpp"], "total"


def _entry(ra, ya, rt, yt, where: dict, refused: list) -> dict | None:
    res = bd_both(ra, ya, rt, yt)
    for what in ("bd", "bd_rate"):
        reason = res.pop("refused_" + what, None)
        if reason is not None:
            refused.append({**where, "what": what, "reason": reason})
    if res["bd"] is None and res["bd_rate_percent"] is None:
        return None
    return {**where, **res}


def _view_rows(anchor, test, colours, metrics, refused) -> tuple[list, list]:
    """The CTC's table: per view x colour; and per metric and colour the mean, min and
    max over the views."""
    la, lt = anchor.get("view_labels"), test.get("view_labels")
    if "views" not in anchor or "views" not in test:
        refused.append({"metric": "*", "colour": "*", "what": "per-view",
                        "reason": "a curve has no per-view values (a result of an older version)"})  # fmt: skip
        return [], []
    if la != lt:
        refused.append({"metric": "*", "colour": "*", "what": "per-view",
                        "reason": "the two curves were rated at different viewpoints"})  # fmt: skip
        return [], []
    rows, summary = [], []
    for m in (m for m in metrics if m in VIEW_METRICS):
        for k, col in enumerate(colours):
            ra, rt, axis = _rate_axis(anchor, test, k)
            got = []
            for i in range(len(la)):
                where = {"metric": m, "view": i, "colour": col, "rate_axis": axis}
                e = _entry(ra, anchor["views"][m][i][k], rt, test["views"][m][i][k], where, refused)
                if e is not None:
                    rows.append(e)
                    got.append(e)
            summary.append(_summary(m, col, got, len(la)))
    return rows, summary


def _summary(metric: str, colour: str, rows: list, n_views: int) -> dict:
    out = {"metric": metric, "colour": colour, "views": n_views}
    for key in ("bd", "bd_rate_percent"):
        vals = [r[key] for r in rows if r[key] is not None]
        full = len(vals) == n_views
        out[key + "_mean"] = float(np.mean(vals)) if full else None
        out[key + "_min"] = float(np.min(vals)) if vals else None
        out[key + "_max"] = float(np.max(vals)) if vals else None
    return out


def bd_tables(anchor: dict, test: dict, colours: list[str], *, metrics=None) -> dict:
    """Both Bjontegaard deltas of ``test`` against ``anchor`` (curves of
    :meth:`hol2lfd_qt.ctc.compare.Comparison.curves`).

    Returns
    -------
    dict
        ``mean``: per metric and colour, of the mean-over-views curves (and the
        hologram-plane SNR): ``bd``, ``bd_rate_percent``, ``fit``, ``rate_axis``;
        ``views``: the CTC's table, per view metric, view and colour;
        ``views_summary``: per view metric and colour the mean, min and max of the table
        (the mean of ``bd`` equals the ``mean`` entry: the fit and the integral are linear
        in the metric values; the mean of ``bd_rate_percent`` does not);
        ``refused``: every delta not computed, with the reason.
    """
    metrics = tuple(metrics or DEFAULT_METRICS)
    refused: list[dict] = []
    mean = []
    for m in metrics:
        for k, col in enumerate(colours):
            try:
                ya, yt = anchor[m][k], test[m][k]
            except (KeyError, IndexError, TypeError):
                refused.append({"metric": m, "colour": col, "what": "bd",
                                "reason": f"a curve has no {m} values"})  # fmt: skip
                continue
            ra, rt, axis = _rate_axis(anchor, test, k)
            e = _entry(ra, ya, rt, yt, {"metric": m, "colour": col, "rate_axis": axis}, refused)
            if e is not None:
                mean.append(e)
    views, summary = _view_rows(anchor, test, colours, metrics, refused)
    return {"mean": mean, "views": views, "views_summary": summary, "refused": refused}
