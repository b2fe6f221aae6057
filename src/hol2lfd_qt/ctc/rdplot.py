"""Rate-distortion plots of ``ctc compare`` results (matplotlib, no pyplot, no GUI).

:func:`rd_figure` draws into a :class:`matplotlib.figure.Figure` (the Compare page embeds
it in Qt; :func:`save_rd_plot` writes it with the Agg canvas).
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.io.atomic import atomic_path

LABELS = {
    "psnr": "PSNR [dB] (mean over views)",
    "ssim": "SSIM (mean over views)",
    "vifp": "VIFp (mean over views)",
    "snr_hol": "hologram-plane SNR [dB]",
    "ssim_hol": "hologram-plane SSIM",
}
COLOURS = {"R": "tab:red", "G": "tab:green", "B": "tab:blue", "Y": "0.2"}
MARKERS = "osD^v<>ph"


def _rates(curve: dict, k: int) -> list:
    """Colour ``k``'s rates: its own when the curve has them (the CTC's), else the totals."""
    per = curve.get("rates_bpp_colour")
    return per[k] if per else curve["rates_bpp"]


def rd_figure(curves: dict[str, dict], colours: list[str], *, metrics=None, figure=None, title=""):
    """Plot ``curves`` (from :meth:`Comparison.curves`) against the rate, one panel per
    metric, one line per codec and colour (against that colour's own rates when the curve
    has them); returns the Figure (``figure`` is cleared and reused when given)."""
    from matplotlib.figure import Figure

    metrics = list(metrics or ("psnr", "ssim", "vifp", "snr_hol"))
    fig = figure if figure is not None else Figure(figsize=(10, 7), dpi=100)
    fig.clear()
    cols = 2 if len(metrics) > 1 else 1
    rows = (len(metrics) + cols - 1) // cols
    for i, m in enumerate(metrics):
        ax = fig.add_subplot(rows, cols, i + 1)
        for j, (codec, c) in enumerate(curves.items()):
            for k, col in enumerate(colours):
                ys = [float(y) if y is not None else float("nan") for y in c[m][k]]
                ax.plot(
                    _rates(c, k),
                    ys,
                    marker=MARKERS[j % len(MARKERS)],
                    color=COLOURS.get(col, None),
                    linestyle=("-", "--", ":", "-.")[j % 4],
                    label=f"{codec} {col}",
                )
        ax.set_xscale("log")
        rates = sorted(
            {float(r) for c in curves.values() for k in range(len(colours)) for r in _rates(c, k)}
        )
        if rates:
            from matplotlib.ticker import FixedLocator, NullLocator

            ax.xaxis.set_major_locator(FixedLocator(rates))
            ax.xaxis.set_minor_locator(NullLocator())
            ax.set_xticklabels([f"{r:g}" for r in rates])
        per = any(c.get("rates_bpp_colour") for c in curves.values())
        ax.set_xlabel("rate [bpp] (each colour's own)" if per else "rate [bpp]")
        ax.set_ylabel(LABELS.get(m, m))
        ax.grid(True, which="both", alpha=0.3)
        if i == 0:
            ax.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_rd_plot(path: str | Path, curves: dict[str, dict], colours: list[str], **kw) -> Path:
    """Write :func:`rd_figure` as PNG (or any format matplotlib knows by suffix)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = rd_figure(curves, colours, **kw)
    FigureCanvasAgg(fig)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png")
    return path
