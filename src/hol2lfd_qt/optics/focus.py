"""Autofocus: the reconstruction distance that maximises a sharpness metric (beyond NRSH).

The hologram's padded spectrum of one colour is computed once; every trial distance is
then a handful of small inverse FFTs (the orthographic sub-band method of
:mod:`hol2lfd_qt.optics.engines.fast`, exact for each band). The metric image is the
*incoherent* sum of the intensities of a 3 × 3 set of direction sub-bands that tile the
band of the view (centre θ, φ = 0, half-width ψ; with ψ = 0 the hologram's whole band).
Out of focus, the sub-band images of a point are displaced from each other by the
parallax (z_o − z)·tan α, so the sum spreads; in focus they coincide. Summing
independent directions also averages the speckle of diffuse scenes, so the metric sees
the texture rather than the speckle.

The search is coarse to fine, in distance and in resolution: a uniform scan of the range,
then scans of 9 samples around the best sample of the previous scan, each a quarter of its
step, until the step is below 4 × ``tolerance_m`` (default tolerance: a tenth of the depth
of focus λ/NA² of the band); the best of the last scan is refined by a parabola. A scan
sampled every Δz only needs images sharp enough to tell distances Δz apart, so coarse
scans take the central part of each sub-band (the same directions, hence the same
parallax, at a lower resolution: FFTs up to 16 times smaller on large holograms), as much
of it as the scan's step needs (:func:`_level_scale`; small holograms always use the whole
sub-bands). Every step checks the cancel token.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.fields import FOCUS_METRICS
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.backend import fast_len, fft, map_threads, workers
from hol2lfd_qt.progress import Progress, check

METRICS = FOCUS_METRICS


@dataclass(frozen=True)
class FocusResult:
    """The outcome of :func:`autofocus`.

    ``best_m`` the distance of the highest metric value (refined by a parabola through the
    samples of the finest scan); ``distances_m``/``values`` every distance sampled at the
    resolution of the first scan (sorted; the first scan, ``best_m`` and any finer sample
    at that resolution) and its metric, one comparable curve; ``local_maxima_m`` the distances of the
    local maxima of the first (uniform) scan, strongest first; ``depth_of_focus_m`` λ/NA²
    of the band used.
    """

    best_m: float
    distances_m: tuple[float, ...]
    values: tuple[float, ...]
    metric: str
    depth_of_focus_m: float
    local_maxima_m: tuple[float, ...] = field(default=())

    def to_dict(self) -> dict:
        """The result as plain JSON types (distances in metres).

        Returns
        -------
        dict
            ``best_m``, ``metric``, ``depth_of_focus_m``, ``local_maxima_m``,
            ``distances_m`` and ``values`` (the metric at each distance).
        """
        return {
            "best_m": self.best_m,
            "metric": self.metric,
            "depth_of_focus_m": self.depth_of_focus_m,
            "local_maxima_m": list(self.local_maxima_m),
            "distances_m": list(self.distances_m),
            "values": list(self.values),
        }


class _FocusStack:
    """One colour's padded spectrum and the sub-band geometry of the metric."""

    def __init__(
        self,
        hologram: Hologram,
        config: NRSHConfig,
        *,
        channel: int,
        h_angle_deg: float,
        aperture_deg: float,
        sub: int = 3,
    ):
        self.h, self.w = hologram.shape
        self.zero_pad = config.zero_pad
        self.pitch = hologram.pitch
        self.lam = hologram.wavelengths[channel]
        ny, nx = prop.asm_padded_shape((self.h, self.w), config.zero_pad)
        self.shape = (ny, nx)
        oy, ox = prop.asm_offset((self.h, self.w), config.zero_pad)
        self.offset = (oy, ox)
        spec = np.zeros((ny, nx), dtype=np.complex64)
        spec[oy : oy + self.h, ox : ox + self.w] = hologram.channel(channel)
        fft(spec[oy : oy + self.h], 1)
        self.spec = fft(spec, 0)
        nyq = self.lam / (2 * max(self.pitch))
        if aperture_deg > 0:
            half = math.sin(math.radians(aperture_deg))
        else:
            # the band the hologram holds: its content (energy) up to 95 %
            half = self._content_halfwidth(nyq)
        s0 = math.sin(math.radians(h_angle_deg))
        if abs(s0) + half > nyq:
            raise ParameterError(
                f"direction band {h_angle_deg:g}° ± {aperture_deg:g}° exceeds "
                f"the sampled spectrum at {self.lam * 1e9:g} nm",
                field="h_angle_deg",
            )
        self.half = half
        self.centre = s0
        step = 2 * half / sub
        self.bands = [
            (s0 - half + (i + 0.5) * step, (j - (sub - 1) / 2) * step, step / 2)
            for i in range(sub)
            for j in range(sub)
        ]
        self.step = step
        self.fx = np.fft.fftfreq(nx, self.pitch[0])
        self.fy = np.fft.fftfreq(ny, self.pitch[1])
        self.m = self._work_shape(1.0)
        self.depth_of_focus_m = self.lam / (half * half)
        self._prepared: dict[float, list] = {}

    def _content_halfwidth(self, nyq: float) -> float:
        """The half-width (sine units) holding 95 % of the spectrum's energy (a histogram
        of the radius over at most about 1024² samples of the spectrum)."""
        ny, nx = self.spec.shape
        d = max(1, min(ny, nx) // 1024)  # every d-th sample: plenty for a 95 % radius
        a = np.abs(self.spec[::d, ::d]) ** 2
        fx = np.abs(np.fft.fftfreq(nx, self.pitch[0])[::d]) * self.lam
        fy = np.abs(np.fft.fftfreq(ny, self.pitch[1])[::d]) * self.lam
        r = np.maximum(fx[None, :], fy[:, None])
        top = float(r.max()) or 1.0
        bins = 4096
        idx = np.minimum((r * (bins / top)).astype(np.int32), bins - 1)
        cum = np.cumsum(np.bincount(idx.ravel(), weights=a.ravel(), minlength=bins))
        k = int(np.searchsorted(cum, 0.95 * cum[-1]))
        return float(min(max((k + 1) * top / bins, 0.02), nyq * 0.98))

    def _work_shape(self, scale: float) -> tuple[int, int]:
        """The FFT size of one sub-band image at ``scale`` (at least twice the band: the
        intensity has twice the field's bandwidth)."""
        ny, nx = self.shape
        px, py = self.pitch
        hw = self.step / 2 * scale
        bx = int(math.ceil(2 * hw / self.lam * nx * px)) + 2
        by = int(math.ceil(2 * hw / self.lam * ny * py)) + 2
        # an FFT-friendly size (2^a 3^b 5^c…): a large prime factor costs ten times more
        return (min(ny, fast_len(2 * by)), min(nx, fast_len(2 * bx)))

    def min_scale(self, pixels: int = 512) -> float:
        """The smallest band scale whose sub-band FFTs keep ``pixels`` samples across
        (1 for small holograms: their images are small already)."""
        return min(1.0, pixels / max(self.m))

    def _bands(self, scale: float) -> list:
        """Per sub-band at ``scale`` (the band's central ``scale`` part: the same directions
        at ``scale`` times the resolution): its rows, columns, weighted spectrum and kz.
        Kept between calls while small; at full size rebuilt each call."""
        if scale in self._prepared:
            return self._prepared[scale]
        out = []
        inv = 1.0 / (self.lam * self.lam)
        for sx, sy, hw in self.bands:
            hw = hw * scale
            cols = np.nonzero(np.abs(self.fx * self.lam - sx) <= hw)[0]
            rows = np.nonzero(np.abs(-self.fy * self.lam - sy) <= hw)[0]
            cols = cols[np.argsort(self.fx[cols])]
            rows = rows[np.argsort(self.fy[rows])]
            arg = inv - (self.fx[cols][None, :] ** 2 + self.fy[rows][:, None] ** 2)
            wgt = np.outer(np.hanning(rows.size + 2)[1:-1], np.hanning(cols.size + 2)[1:-1])
            block = (self.spec[np.ix_(rows, cols)] * np.where(arg > 0, wgt, 0)).astype(np.complex64)
            out.append((block, np.sqrt(np.maximum(arg, 0)).astype(np.float32)))
        if sum(b.size for b, _ in out) <= 24 * 2**20:
            self._prepared[scale] = out
        return out

    def image(self, z: float, cancel, scale: float = 1.0) -> np.ndarray:
        """The incoherent sum of the sub-band intensities at distance ``z`` (region), from
        the central ``scale`` part of each sub-band (coarser images, same parallax). The
        sub-bands run in parallel threads (one FFT thread each)."""
        ny, nx = self.shape
        my, mx = self._work_shape(scale)
        fy_, fx_ = (2, 2) if self.zero_pad else (1, 1)
        # the hologram region of the padded period (sample l at padded position l·N/M)
        oy, ox = self.offset
        r0, c0 = int(round(oy * my / ny)), int(round(ox * mx / nx))
        rows, cols = slice(r0, r0 + my // fy_), slice(c0, c0 + mx // fx_)
        phase = -2j * np.pi * z

        def band(item):
            block, kz = item
            work = np.zeros((my, mx), dtype=np.complex64)
            np.multiply(block, np.exp(phase * kz), out=work[: block.shape[0], : block.shape[1]])
            u = fft(work, (0, 1), inverse=True, nw=1)[rows, cols]
            return u.real**2 + u.imag**2

        acc = None
        check(cancel)
        for i in map_threads(band, self._bands(scale), workers()):
            check(cancel)
            acc = i if acc is None else acc + i
        return acc


def sharpness(img: np.ndarray, metric: str = "tenengrad", *, bin_px: int = 2) -> float:
    """A scale-free sharpness of a non-negative image (higher is sharper).

    ``tenengrad``: mean squared gradient of the 2 × 2-binned image over its squared mean;
    ``variance``: variance over squared mean; ``concentration``: Σ I² / (Σ I)² × size.

    Parameters
    ----------
    img : ndarray (ny, nx)
        Intensity or amplitude, non-negative.
    metric : {"tenengrad", "variance", "concentration"}
        The sharpness measure.
    bin_px : int
        Side of the square bins averaged before the measure (pixels; 1 = none).

    Returns
    -------
    float
        The sharpness (dimensionless); 0 for an image whose mean is not positive.
    """
    a = np.asarray(img, dtype=np.float64)
    b = max(int(bin_px), 1)
    h, w = (a.shape[0] // b) * b, (a.shape[1] // b) * b
    a = a[:h, :w].reshape(h // b, b, w // b, b).mean(axis=(1, 3))
    m = a.mean()
    if m <= 0:
        return 0.0
    if metric == "tenengrad":
        gy, gx = np.gradient(a)
        return float((gx * gx + gy * gy).mean() / (m * m))
    if metric == "variance":
        return float(a.var() / (m * m))
    if metric == "concentration":
        return float((a * a).sum() / (a.sum() ** 2) * a.size)
    raise ParameterError(f"expected one of {', '.join(METRICS)}, got {metric!r}", field="metric")


def _check_focus_args(config, z_range_m, metric, aperture_deg, samples):
    """(z0, z1, samples) after the checks of :func:`autofocus` (ParameterError naming
    the field)."""
    if metric not in METRICS:
        raise ParameterError(
            f"expected one of {', '.join(METRICS)}, got {metric!r}", field="metric"
        )
    z0, z1 = (float(v) for v in z_range_m)
    if not (math.isfinite(z0) and math.isfinite(z1)) or not z0 < z1:
        raise ParameterError(f"expected MIN < MAX (metres), got {z0:g} {z1:g}", field="z_range_m")
    if config.method != "asm":
        raise ParameterError("autofocus needs method asm", field="method")
    if not 0 <= aperture_deg < 89:
        raise ParameterError(
            f"expected 0 <= aperture < 89 degrees, got {aperture_deg}", field="aperture_deg"
        )
    return z0, z1, max(int(samples), 5)


def _local_maxima(vals: np.ndarray) -> list[int]:
    """Indices of the local maxima of a scan, the highest first."""
    n = vals.size
    peaks = [
        i
        for i in range(n)
        if (i == 0 or vals[i] > vals[i - 1]) and (i == n - 1 or vals[i] >= vals[i + 1])
    ]
    peaks.sort(key=lambda i: -vals[i])
    return peaks


def _roi_crop(roi):
    """The crop function of a region (x0, y0, x1, y1) in fractions (ParameterError,
    field "roi", when it is not inside [0, 1]²); identity for ``None``."""
    if roi is None:
        return lambda img: img
    x0r, y0r, x1r, y1r = (float(v) for v in roi)
    if not (0 <= x0r < x1r <= 1 and 0 <= y0r < y1r <= 1):
        raise ParameterError(
            f"expected 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1, got {roi}", field="roi"
        )

    def crop(img):
        hh, ww = img.shape
        return img[
            int(y0r * hh) : max(int(y1r * hh), int(y0r * hh) + 4),
            int(x0r * ww) : max(int(x1r * ww), int(x0r * ww) + 4),
        ]

    return crop


def _level_scale(stack, step: float, smin: float) -> float:
    """The band scale of a scan sampled every ``step`` metres: its metric's peak (about
    the depth of focus over the scale wide) spans about four samples (at least ``smin``;
    at most 1, the whole sub-bands)."""
    return min(1.0, max(smin, 0.25 * stack.depth_of_focus_m / step))


def _vertex(zs: list[float], vals: list[float]) -> float:
    """The distance of the highest sample, refined by the parabola through it and its two
    neighbours (uniform spacing; the vertex kept within one spacing)."""
    i = int(np.argmax(vals))
    if not 0 < i < len(zs) - 1:
        return zs[i]
    a, b, c = vals[i - 1], vals[i], vals[i + 1]
    den = a - 2 * b + c
    if den >= 0:
        return zs[i]
    h = zs[i + 1] - zs[i]
    return zs[i] + float(np.clip(0.5 * h * (a - c) / den, -h, h))


def _levels(z_range, samples: int, tol: float) -> list[tuple[int, float]]:
    """The plan of the scans: (samples, step) of the uniform scan, then of each finer scan
    (9 samples, a quarter of the step) and of the last one (5 samples over the same span,
    half its step) once a 9-sample scan would step below ``4 · tol``."""
    z0, z1 = z_range
    step = (z1 - z0) / (samples - 1)
    plan = [(samples, step)]
    while step > 4 * tol:
        if step / 4 <= 4 * tol:
            plan.append((5, step / 2))
            break
        step /= 4
        plan.append((9, step))
    return plan


def _scan(stack, crop, metric, z_range, samples, tol, cancel):
    """Generator, coarse to fine (:func:`_levels`): each scan centred on the best sample of
    the previous one, each at the band scale its step needs (:func:`_level_scale`: small
    FFTs for the coarse scans), the best of the last refined by a parabola. Returns (best distance, {distance: metric} at the first scan's scale, the
    first scan, its local maxima)."""
    z0, z1 = z_range
    smin = stack.min_scale()
    plan = _levels(z_range, samples, tol)
    seen: dict[float, dict[float, float]] = {}
    total = sum(n for n, _ in plan) + 1
    done = 0

    def evaluate(zs, scale):
        nonlocal done
        level = seen.setdefault(scale, {})
        for z in zs:
            z = float(z)
            if z not in level:
                level[z] = sharpness(crop(stack.image(z, cancel, scale)), metric)
            done += 1
            yield Progress(
                "focus",
                min(done, total),
                total,
                f"z = {z * 1e3:.5g} mm ({'coarse' if scale < 1 else 'fine'})",
                payload=(z, level[z], scale),
            )

    first = [float(z) for z in np.linspace(z0, z1, samples)]
    s0 = scale = _level_scale(stack, plan[0][1], smin) if len(plan) > 1 else 1.0
    yield from evaluate(first, s0)
    peaks = _local_maxima(np.array([seen[s0][z] for z in first]))
    zs = first
    for n, step in plan[1:]:
        best = zs[int(np.argmax([seen[scale][z] for z in zs]))]
        half = step * (n - 1) / 2
        lo, hi = max(z0, best - half), min(z1, best + half)
        zs = [float(z) for z in np.linspace(lo, hi, n)]
        scale = _level_scale(stack, step, smin)
        yield from evaluate(zs, scale)
    best = _vertex(zs, [seen[scale][z] for z in zs])
    yield from evaluate([best], s0)  # on the plotted curve too
    return best, seen[s0], first, peaks


def autofocus(
    hologram: Hologram,
    config: NRSHConfig,
    *,
    z_range_m: tuple[float, float],
    h_angle_deg: float = 0.0,
    aperture_deg: float = 0.0,
    metric: str = "tenengrad",
    channel: int | None = None,
    samples: int = 25,
    tolerance_m: float | None = None,
    roi: tuple[float, float, float, float] | None = None,
    cancel=None,
):
    """Find the distance of best focus in ``z_range_m`` (a generator; ``drive`` it).

    Parameters
    ----------
    hologram, config
        The hologram and its NRSH config (zero padding is honoured; ASM).
    z_range_m : (float, float)
        Search range (metres, NRSH sign convention); min < max.
    h_angle_deg, aperture_deg : float
        The direction band whose images are compared (ψ = 0: the whole band).
    metric : str
        One of :data:`METRICS` (see :func:`sharpness`).
    channel : int, optional
        Colour channel used (default: the middle one, green for BCOM).
    samples : int
        Distances of the first, uniform scan (≥ 5); each refinement uses 9.
    tolerance_m : float, optional
        Stop when the sampling step is below this (default: depth of focus / 10).
    roi : (x0, y0, x1, y1), optional
        Region of the image the metric looks at, in fractions of its width and height
        (x to the right, y down from the top row); default the whole image.

    Yields
    ------
    Progress
        stage "focus", one event per sampled distance.

    Returns
    -------
    FocusResult
    """
    z0, z1, samples = _check_focus_args(config, z_range_m, metric, aperture_deg, samples)
    crop = _roi_crop(roi)
    c = hologram.channels // 2 if channel is None else int(channel)
    if not 0 <= c < hologram.channels:
        raise ParameterError(f"channel {c} not in 0..{hologram.channels - 1}", field="channel")
    check(cancel)
    stack = _FocusStack(
        hologram, config, channel=c, h_angle_deg=h_angle_deg, aperture_deg=aperture_deg
    )
    tol = tolerance_m if tolerance_m is not None else stack.depth_of_focus_m / 10
    best, seen, first, peaks = yield from _scan(stack, crop, metric, (z0, z1), samples, tol, cancel)
    zs = sorted(seen)
    return FocusResult(
        best_m=float(best),
        distances_m=tuple(zs),
        values=tuple(seen[z] for z in zs),
        metric=metric,
        depth_of_focus_m=float(stack.depth_of_focus_m),
        local_maxima_m=tuple(float(first[i]) for i in peaks),
    )


def plot_focus(result: FocusResult, path, *, title: str = "") -> None:
    """Write the metric against distance as a PNG (matplotlib Agg), atomically.

    Parameters
    ----------
    result : FocusResult
        The scan to plot (distances in metres, shown in mm; the best one marked).
    path : str or Path
        The PNG file written.
    title : str
        The plot's title.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.6), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    z = np.array(result.distances_m) * 1e3
    ax.plot(z, result.values, ".-", lw=1)
    ax.axvline(result.best_m * 1e3, color="r", lw=1, label=f"best {result.best_m * 1e3:.5g} mm")
    ax.set_xlabel("distance z (mm)")
    ax.set_ylabel(f"{result.metric} (a.u.)")
    if title:
        ax.set_title(title)
    ax.legend(loc="best")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
