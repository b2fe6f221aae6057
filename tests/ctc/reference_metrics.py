"""The CTC metrics as implemented before the speed-up (kept verbatim as the reference the
faster ones must equal to 1e-12): SSIM through scikit-image on the edge-padded image,
VIFp with full-size "constant" filters cropped to the valid region."""

from __future__ import annotations

import math

import numpy as np

VIF_EPS = 1e-10


def ssim_reference(a, b, *, data_range: float = 65535.0, sigma: float = 1.5) -> float:
    from skimage.metrics import structural_similarity

    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    r = int(math.ceil(3 * sigma))
    pa, pb = np.pad(a, r, mode="edge"), np.pad(b, r, mode="edge")
    _, smap = structural_similarity(
        pa,
        pb,
        data_range=float(data_range),
        gaussian_weights=True,
        sigma=sigma,
        truncate=r / sigma,
        use_sample_covariance=False,
        full=True,
    )
    return float(np.mean(smap[r:-r, r:-r]))


def _gauss1d(n: int) -> np.ndarray:
    sigma = n / 5.0
    x = np.arange(n) - (n - 1) / 2
    g = np.exp(-(x**2) / (2 * sigma**2))
    return g / g.sum()


def _filter_valid(img: np.ndarray, g: np.ndarray) -> np.ndarray:
    from scipy.ndimage import correlate1d

    r = g.size // 2
    rows = correlate1d(img, g, axis=0, mode="constant")[r : img.shape[0] - r]
    return correlate1d(rows, g, axis=1, mode="constant")[:, r : img.shape[1] - r]


def vifp_reference(ref, test, *, noise_var: float = 2.0) -> float:
    a, b = np.asarray(ref, dtype=np.float64), np.asarray(test, dtype=np.float64)
    num = den = 0.0
    for scale in range(1, 5):
        g = _gauss1d(2 ** (5 - scale) + 1)
        if scale > 1:
            a = _filter_valid(a, g)[::2, ::2]
            b = _filter_valid(b, g)[::2, ::2]
        mu1, mu2 = _filter_valid(a, g), _filter_valid(b, g)
        s1 = np.maximum(_filter_valid(a * a, g) - mu1 * mu1, 0)
        s2 = np.maximum(_filter_valid(b * b, g) - mu2 * mu2, 0)
        s12 = _filter_valid(a * b, g) - mu1 * mu2
        gain = s12 / (s1 + VIF_EPS)
        sv = s2 - gain * s12
        low1 = s1 < VIF_EPS
        gain[low1], sv[low1], s1[low1] = 0, s2[low1], 0
        low2 = s2 < VIF_EPS
        gain[low2], sv[low2] = 0, 0
        neg = gain < 0
        sv[neg], gain[neg] = s2[neg], 0
        sv = np.maximum(sv, VIF_EPS)
        num += float(np.sum(np.log10(1 + gain**2 * s1 / (sv + noise_var))))
        den += float(np.sum(np.log10(1 + s1 / noise_var)))
    return num / den if den > 0 else math.nan
