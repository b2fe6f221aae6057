"""The CTC quality metrics (docs/ctc.md, "Metrics").

Reconstruction (object-plane) metrics, per view and colour on the 16-bit images:

* :func:`psnr` — 10·log10(peak²/MSE), peak 65535 (MATLAB ``psnr`` for uint16);
* :func:`ssim` — MATLAB's ``ssim`` defaults: Gaussian weights σ = 1.5 (11 × 11),
  replicate padding, K = (0.01, 0.03), data range 65535, mean of the full-size map
  (separable filters with "nearest" borders, which is MATLAB's replicate padding);
* :func:`vifp` — LIVE's multi-scale pixel-domain VIF (``vifp_mscale``): 4 scales, σ_n² = 2,
  Gaussian kernels of 17, 9, 5, 3 taps (σ = N/5), "valid" filtering, subsampling by 2 from
  the first sample. Separable filters (the kernels are separable), so 16K views stay cheap.

Both are computed in strips of rows (each with its window's halo, so every map value is
the whole-image one) on threads: SciPy's filters and NumPy's arithmetic release the GIL.

Hologram-plane metrics per colour: :func:`snr_hologram` (Frobenius SNR),
:func:`ssim_hologram` (mean of the SSIM of the real and of the imaginary parts, data range
1 as MATLAB's default for floating-point input), :func:`ussim_hologram` (the same after
mapping both to [0, 1]) and, for binary holograms, :func:`hamming_hologram`.

Bjontegaard: :func:`bd_delta` and :func:`bd_rate` (:mod:`hol2lfd_qt.ctc.bd`).
"""

from __future__ import annotations

import math
import os
import threading

import numpy as np

from hol2lfd_qt.ctc.bd import bd_delta, bd_rate  # noqa: F401 (their first home)
from hol2lfd_qt.errors import ParameterError

PEAK_16 = 65535.0
SSIM_SIGMA = 1.5
SSIM_RADIUS = 5  # 2·ceil(3σ)+1 = 11 taps
VIF_NOISE_VAR = 2.0
VIF_EPS = 1e-10


def _pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        raise ParameterError(f"images differ in shape: {a.shape} vs {b.shape}", field="image")
    return a.astype(np.float64), b.astype(np.float64)


def mse(ref, test) -> float:
    """Mean squared difference (float64)."""
    a, b = _pair(ref, test)
    return float(np.mean((a - b) ** 2))


def psnr(ref, test, *, peak: float = PEAK_16) -> float:
    """PSNR in dB, 10·log10(peak²/MSE); ``inf`` for identical images.

    >>> psnr(np.zeros((4, 4)), np.ones((4, 4)), peak=255)
    48.13080360867909
    """
    m = mse(ref, test)
    return math.inf if m == 0 else 10 * math.log10(peak**2 / m)


def _workers(workers: int | None) -> int:
    return max(1, int(workers)) if workers is not None else min(8, os.cpu_count() or 1)


STRIP_ROWS = 128  # rows per strip: SciPy's filter along the rows is ~2x faster on strips


def _strips(n: int) -> list[tuple[int, int]]:
    """Row ranges [s, e) of :data:`STRIP_ROWS` rows covering ``n`` rows."""
    return [(s, min(n, s + STRIP_ROWS)) for s in range(0, n, STRIP_ROWS)]


def _run(fn, items, workers: int) -> list:
    """``fn`` over ``items`` in order, on ``workers`` threads (SciPy's filters and NumPy's
    arithmetic release the GIL)."""
    if workers == 1 or len(items) == 1:
        return [fn(i) for i in items]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=min(workers, len(items))) as pool:
        return list(pool.map(fn, items))


def _gauss_taps(sigma: float, radius: int) -> np.ndarray:
    """SciPy's ``gaussian_filter`` weights (the same expression, so the same numbers)."""
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-0.5 / (sigma * sigma) * x**2)
    return g / g.sum()


def _buf(ws: dict, key: str, shape: tuple[int, int]) -> np.ndarray:
    """A float64 work array of ``shape`` kept in ``ws`` (allocated again when the shape
    changes): the strips reuse their buffers instead of asking the allocator for
    megabytes each time (which glibc serves by mmap, with page faults, until a large free
    raises its threshold)."""
    arr = ws.get(key)
    if arr is None or arr.shape != shape:
        arr = ws[key] = np.empty(shape)
    return arr


def _sep_t(xt: np.ndarray, g: np.ndarray, mode: str, rows: slice, cols: slice) -> np.ndarray:
    """The separable filter g ⊗ g of a strip given TRANSPOSED (``xt`` = strip.T,
    contiguous): along the strip's columns first (contiguous lines of ``xt``), the rows
    ``rows`` of that kept and transposed back, then along the rows, columns ``cols`` kept.
    The same 1-D filters in the same order as filtering the strip along axis 0, then
    axis 1 — the same numbers — but on contiguous lines (~2x faster than SciPy's strided
    axis-0 pass)."""
    from scipy.ndimage import correlate1d

    down = correlate1d(xt, g, axis=1, mode=mode)[:, rows]
    return correlate1d(np.ascontiguousarray(down.T), g, axis=1, mode=mode)[:, cols]


def _ssim_strip(a, b, span: tuple[int, int], w: np.ndarray, cs: tuple[float, float], ws: dict):
    """The sum of the SSIM map over the rows [s, e) of ``span`` (the strip read with its
    window's halo), in the thread's reused buffers ``ws``."""
    from scipy.ndimage import correlate1d

    c1, c2 = cs
    r, n = w.size // 2, a.shape[0]
    s, e = span
    lo, hi = max(0, s - r), min(n, e + r)
    full, part = (a.shape[1], hi - lo), (e - s, a.shape[1])
    at, bt = _buf(ws, "at", full), _buf(ws, "bt", full)
    np.copyto(at, a[lo:hi].T)
    np.copyto(bt, b[lo:hi].T)
    sq, ab = _buf(ws, "sq", full), _buf(ws, "ab", full)
    np.multiply(at, at, out=sq)
    np.multiply(bt, bt, out=ab)
    sq += ab  # σ1² + σ2² only appear summed: one filter of a² + b² instead of two
    np.multiply(at, bt, out=ab)
    keep = slice(s - lo, e - lo)

    def f(xt, key):
        down = _buf(ws, "down", full)
        correlate1d(xt, w, axis=1, mode="nearest", output=down)
        t = _buf(ws, "t", part)
        np.copyto(t, down[:, keep].T)
        out = _buf(ws, key, part)
        correlate1d(t, w, axis=1, mode="nearest", output=out)
        return out

    mu1, mu2, both, s12 = f(at, "mu1"), f(bt, "mu2"), f(sq, "both"), f(ab, "s12")
    m12, msq = _buf(ws, "m12", part), _buf(ws, "msq", part)
    np.multiply(mu1, mu2, out=m12)
    np.multiply(mu1, mu1, out=msq)
    mu2 *= mu2
    msq += mu2
    s12 -= m12
    m12 *= 2  # num = (2 m12 + c1)(2 s12 + c2), in m12
    m12 += c1
    s12 *= 2
    s12 += c2
    m12 *= s12
    both -= msq  # den = (msq + c1)(both - msq + c2), in msq
    both += c2
    msq += c1
    msq *= both
    m12 /= msq
    return float(np.sum(m12))


def ssim(
    ref, test, *, data_range: float = PEAK_16, sigma: float = SSIM_SIGMA, workers: int | None = None
) -> float:
    """MATLAB-compatible SSIM of two 2-D images (see the module docstring).

    Separable Gaussian filters with replicate ("nearest") borders, computed in strips of
    rows (each strip reads its window's halo, so every map value is the full-image one)
    on ``workers`` threads.

    Parameters
    ----------
    ref, test : ndarray (H, W)
        Any real dtype; compared in float64.
    data_range : float
        L in C1 = (0.01 L)², C2 = (0.03 L)² (65535 for uint16 images).
    sigma : float
        Gaussian window σ in samples.
    workers : int, optional
        Threads (default: the CPU count, at most 8).

    Returns
    -------
    float
        The mean of the SSIM map over the whole image (1 for identical images).
    """
    a, b = _pair(ref, test)
    if a.ndim != 2:
        raise ParameterError(f"expected a 2-D image, got shape {a.shape}", field="image")
    r = int(math.ceil(3 * sigma))
    w = _gauss_taps(sigma, r)
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    n = a.shape[0]

    local = threading.local()

    def strip(span: tuple[int, int]) -> float:
        return _ssim_strip(a, b, span, w, (c1, c2), local.__dict__)

    total = sum(_run(strip, _strips(n), _workers(workers)))
    return total / a.size


def _gauss1d(n: int) -> np.ndarray:
    """MATLAB ``fspecial('gaussian', n, n/5)``'s 1-D factor (normalised to sum 1)."""
    sigma = n / 5.0
    x = np.arange(n) - (n - 1) / 2
    g = np.exp(-(x**2) / (2 * sigma**2))
    return g / g.sum()


def _filter_valid(img: np.ndarray, g: np.ndarray, step: int = 1) -> np.ndarray:
    """2-D "valid" correlation with the separable kernel g ⊗ g (odd length), every
    ``step``-th row and column of it from the first (only those are computed)."""
    return _filter_valid_t(np.ascontiguousarray(img.T), g, step)


def _filter_valid_t(xt: np.ndarray, g: np.ndarray, step: int = 1) -> np.ndarray:
    """:func:`_filter_valid` of the image whose transpose is ``xt`` (contiguous)."""
    r = g.size // 2
    n, m = xt.shape[1], xt.shape[0]
    return _sep_t(xt, g, "constant", slice(r, n - r, step), slice(r, m - r, step))


def _downsample(img: np.ndarray, g: np.ndarray, workers: int) -> np.ndarray:
    """``_filter_valid(img, g)[::2, ::2]`` computed in strips of output rows (output row
    j is centred on input row r + 2j and needs input rows 2j .. 2j + 2r)."""
    r = g.size // 2
    n = (img.shape[0] - 2 * r + 1) // 2
    parts = _run(
        lambda sp: _filter_valid(img[2 * sp[0] : 2 * sp[1] - 1 + 2 * r], g, 2), _strips(n), workers
    )
    return np.concatenate(parts, axis=0)


def _vif_terms(a, b, g, noise_var: float) -> tuple[float, float]:
    """Σ log10(1 + g²σ1²/(σv² + σn²)) and Σ log10(1 + σ1²/σn²) over one block's "valid"
    region (``vifp_mscale``'s corrections, in its order). The filters run in the former
    order (along the columns first): VIFp's thresholds at 1e-10 are below the rounding of
    16-bit variances, so another order would move flat-region pixels across them."""
    f = _filter_valid_t
    at, bt = np.ascontiguousarray(a.T), np.ascontiguousarray(b.T)
    mu1, mu2 = f(at, g), f(bt, g)
    s1 = np.maximum(f(at * at, g) - mu1 * mu1, 0)
    s2 = np.maximum(f(bt * bt, g) - mu2 * mu2, 0)
    s12 = f(at * bt, g) - mu1 * mu2
    del mu1, mu2
    gain = s12 / (s1 + VIF_EPS)
    sv = s2 - gain * s12
    low1 = s1 < VIF_EPS  # the corrections in vifp_mscale's order, without fancy indexing
    np.copyto(gain, 0.0, where=low1)
    np.copyto(sv, s2, where=low1)
    np.copyto(s1, 0.0, where=low1)
    low2 = s2 < VIF_EPS
    np.copyto(gain, 0.0, where=low2)
    np.copyto(sv, 0.0, where=low2)
    neg = gain < 0
    np.copyto(sv, s2, where=neg)
    np.copyto(gain, 0.0, where=neg)
    np.maximum(sv, VIF_EPS, out=sv)
    # log10(1 + g²·σ1²/(σv² + σn²)) and log10(1 + σ1²/σn²), in place
    gain *= gain
    gain *= s1
    sv += noise_var
    gain /= sv
    gain += 1
    num = float(np.sum(np.log10(gain, out=gain)))
    s1 /= noise_var
    s1 += 1
    den = float(np.sum(np.log10(s1, out=s1)))
    return num, den


def vifp(ref, test, *, noise_var: float = VIF_NOISE_VAR, workers: int | None = None) -> float:
    """Multi-scale pixel-domain VIF of ``test`` against the reference ``ref`` (2-D).

    The reference comes first (the order matters). 1 for identical images and for a
    constant offset, 0 when ``test`` is constant, above 1 for a contrast gain; NaN for a
    constant reference (0/0, as in MATLAB). Each scale's statistics are computed in strips
    of rows (with the window's halo) on ``workers`` threads.

    Raises
    ------
    ParameterError
        For images smaller than the scales need (at least 41 × 41).
    """
    a, b = _pair(ref, test)
    if a.ndim != 2 or min(a.shape) < 41:
        raise ParameterError(
            f"expected a 2-D image of at least 41 x 41, got {a.shape}", field="image"
        )
    nw = _workers(workers)
    num = den = 0.0
    for scale in range(1, 5):
        g = _gauss1d(2 ** (5 - scale) + 1)
        if scale > 1:
            a, b = _downsample(a, g, nw), _downsample(b, g, nw)
        k = g.size - 1  # the valid region of rows [s, e) needs input rows [s, e + k)
        spans = _strips(a.shape[0] - k)
        parts = _run(
            lambda sp, a=a, b=b, g=g, k=k: _vif_terms(
                a[sp[0] : sp[1] + k], b[sp[0] : sp[1] + k], g, noise_var
            ),
            spans,
            nw,
        )
        num += sum(p[0] for p in parts)
        den += sum(p[1] for p in parts)
    return num / den if den > 0 else math.nan


def image_metrics(ref: np.ndarray, test: np.ndarray) -> dict[str, list[float]]:
    """PSNR, SSIM and VIFp per colour channel of two (H, W, C) uint16 images."""
    a, b = np.asarray(ref), np.asarray(test)
    if a.ndim == 2:
        a, b = a[:, :, None], b[:, :, None]
    chans = range(a.shape[2])
    return {
        "psnr": [psnr(a[:, :, c], b[:, :, c]) for c in chans],
        "ssim": [ssim(a[:, :, c], b[:, :, c]) for c in chans],
        "vifp": [vifp(a[:, :, c], b[:, :, c]) for c in chans],
    }


def snr_hologram(ref: np.ndarray, test: np.ndarray) -> list[float]:
    """10·log10(‖X_c‖²/‖X_c − X̂_c‖²) per colour of two complex (H, W, C) fields (dB)."""
    x, y = np.asarray(ref), np.asarray(test)
    if x.shape != y.shape:
        raise ParameterError(f"holograms differ in shape: {x.shape} vs {y.shape}", field="hologram")
    if x.ndim == 2:
        x, y = x[:, :, None], y[:, :, None]
    out = []
    for c in range(x.shape[2]):
        xc = x[:, :, c].astype(np.complex128)
        e = float(np.sum(np.abs(xc - y[:, :, c]) ** 2))
        s = float(np.sum(np.abs(xc) ** 2))
        out.append(math.inf if e == 0 else 10 * math.log10(s / e))
    return out


def ssim_hologram(ref: np.ndarray, test: np.ndarray, *, data_range: float = 1.0) -> list[float]:
    """Mean of the SSIM of the real parts and of the imaginary parts, per colour.

    ``data_range`` 1 is MATLAB's default for floating-point data, which the CTC uses
    whatever the values' range (docs/ctc.md).
    """
    x, y = np.asarray(ref), np.asarray(test)
    if x.shape != y.shape:
        raise ParameterError(f"holograms differ in shape: {x.shape} vs {y.shape}", field="hologram")
    if x.ndim == 2:
        x, y = x[:, :, None], y[:, :, None]
    return [
        0.5
        * (
            ssim(x[:, :, c].real, y[:, :, c].real, data_range=data_range)
            + ssim(x[:, :, c].imag, y[:, :, c].imag, data_range=data_range)
        )
        for c in range(x.shape[2])
    ]


def _planes(ref, test) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.asarray(ref), np.asarray(test)
    if x.shape != y.shape:
        raise ParameterError(f"holograms differ in shape: {x.shape} vs {y.shape}", field="hologram")
    return (x[:, :, None], y[:, :, None]) if x.ndim == 2 else (x, y)


def ussim_hologram(ref: np.ndarray, test: np.ndarray) -> list[float]:
    """The CTC's ``ussim_hol`` per colour: the real/imaginary SSIM average after mapping
    both parts to [0, 1] with m = max|ref| of that colour — the decoded part as
    clip(t/m, −1, 1)/2 + ½, the reference's as ref/m/2 + ½ (data range 1). NaN for an
    all-zero reference."""
    x, y = _planes(ref, test)
    out = []
    for c in range(x.shape[2]):
        xc, yc = x[:, :, c].astype(np.complex128), y[:, :, c].astype(np.complex128)
        m = float(np.max(np.abs(xc))) if xc.size else 0.0
        if m == 0:
            out.append(math.nan)
            continue
        vals = []
        for part in (np.real, np.imag):
            r = part(xc) / m / 2 + 0.5
            t = np.clip(part(yc) / m, -1, 1) / 2 + 0.5
            vals.append(ssim(t, r, data_range=1.0))
        out.append(0.5 * (vals[0] + vals[1]))
    return out


def is_binary(field: np.ndarray) -> bool:
    """The CTC's test for a binary hologram: boolean, or fewer than 3 distinct values."""
    f = np.asarray(field)
    if f.dtype == np.bool_:
        return True
    flat = f.reshape(-1)
    if flat.size > 4096 and np.unique(flat[:4096]).size >= 3:  # the usual case, cheaply
        return False
    return np.unique(flat).size < 3


def hamming_hologram(ref: np.ndarray, test: np.ndarray) -> list[int]:
    """The CTC's ``hamming_hol`` of binary holograms per colour: the number of samples
    where the two differ. For 0/1 data this is the CTC's ``nnz(xor(X, X̂))``; for other
    two-valued data (±1) MATLAB's ``xor`` would see both values as "true" and count
    nothing, so the samples that differ are counted instead (docs/ctc.md).

    Raises
    ------
    ParameterError
        When either hologram is not binary (:func:`is_binary`).
    """
    x, y = _planes(ref, test)
    for name, f in (("reference", x), ("decoded", y)):
        if not is_binary(f):
            raise ParameterError(
                f"the {name} hologram is not binary (3 or more distinct values)", field="hamming"
            )
    return [int(np.count_nonzero(x[:, :, c] != y[:, :, c])) for c in range(x.shape[2])]
