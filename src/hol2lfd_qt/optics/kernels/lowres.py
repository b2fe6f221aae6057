"""NRSH 13's low-resolution modes (docs/nrsh_port.md part 2 §8): the Fourier resize and the two
diffraction-limited (``resize_fun`` DR) ratios, without and with ``targetres``. Float64."""

from __future__ import annotations

import math
import warnings

import numpy as np

from hol2lfd_qt.errors import ParameterError

AX = (0, 1)


def _crop(s: np.ndarray, d: tuple[int, int]) -> np.ndarray:
    r0 = (s.shape[0] - d[0]) // 2
    c0 = (s.shape[1] - d[1]) // 2
    return s[r0 : r0 + d[0], c0 : c0 + d[1]]


def _pad(s: np.ndarray, d: tuple[int, int]) -> np.ndarray:
    out = np.zeros((d[0], d[1], *s.shape[2:]), dtype=s.dtype)
    r0 = 0 if d[0] == 1 else (d[0] - s.shape[0]) // 2
    c0 = 0 if d[1] == 1 else (d[1] - s.shape[1]) // 2
    out[r0 : r0 + s.shape[0], c0 : c0 + s.shape[1]] = s
    return out


def _to(s: np.ndarray, d: tuple[int, int]) -> np.ndarray:
    """Centre-crop or zero-pad each axis of ``s`` to ``d``."""
    if d[0] < s.shape[0]:
        s = _crop(s, (d[0], s.shape[1]))
    elif d[0] > s.shape[0]:
        s = _pad(s, (d[0], s.shape[1]))
    if d[1] < s.shape[1]:
        s = _crop(s, (s.shape[0], d[1]))
    elif d[1] > s.shape[1]:
        s = _pad(s, (s.shape[0], d[1]))
    return s


def fourier_resize(image: np.ndarray, ratio) -> np.ndarray:
    """NRSH's ``diff_resize2``: a real image resized by ratio ρ = (ρ_r, ρ_c) in frequency.

    D = ceil([R, C]·ρ); unchanged if both |D − [R, C]| < 1. S =
    fftshift(fft2(ifftshift(A)))/√(RC), centre-cropped (both ρ < 1) or zero-padded (both
    > 1) to D; mixed ratios go by rows first (to (D_r, C)), then columns to (R, D_c) — so a
    row crop is padded back to R (NRSH's order). Out = |fftshift(√(D_r·D_c)·ifft2(ifftshift(S)))|.

    Parameters
    ----------
    image : real ndarray (R, C[, ch])
    ratio : float or (float, float)

    Returns
    -------
    float64 ndarray
    """
    a = np.asarray(image, dtype=np.float64)
    rho = np.broadcast_to(np.asarray(ratio, dtype=np.float64), (2,))
    r, c = a.shape[:2]
    d = (math.ceil(r * rho[0]), math.ceil(c * rho[1]))
    if abs(d[0] - r) < 1 and abs(d[1] - c) < 1:
        return a
    s = np.fft.fftshift(np.fft.fft2(np.fft.ifftshift(a, axes=AX), axes=AX), axes=AX)
    s = s / math.sqrt(r * c)
    if (rho < 1).all() or (rho > 1).all():
        s = _to(s, d)
    else:  # rows first, then the columns with the rows back at R (NRSH's order)
        if rho[0] != 1:
            s = _to(s, (d[0], c))
        if rho[1] != 1:
            s = _to(s, (r, d[1]))
    out = math.sqrt(d[0] * d[1]) * np.fft.ifft2(np.fft.ifftshift(s, axes=AX), axes=AX)
    return np.abs(np.fft.fftshift(out, axes=AX))


def _pitches(pixel_pitch) -> tuple[float, float]:
    p = np.atleast_1d(np.asarray(pixel_pitch, dtype=np.float64))
    return (float(p[0]), float(p[-1])) if p.size > 1 else (float(p[0]), float(p[0]))


def aperture_ratio(*, wlen, distance_m: float, pixel_pitch, aperture_px) -> np.ndarray:
    """The DR ratio of one view (NRSH ``diff_resize``): ρ_k = min(B·p_k/2, 1), returned as
    p·(ρ/p) (float64, NRSH's order).

    a_1 = ap_rows·p_1, a_2 = ap_rows·p_2 (the column count is not used); f(x, y) =
    (x + y)/(λ√(x² + y² + z²)), B = |f(a_1/2, a_2/2) − f(−a_1/2, −a_2/2)|, λ = min(wlen).

    Parameters
    ----------
    wlen : sequence of float
    distance_m : float
    pixel_pitch : float or (float, float)
    aperture_px : (int, int)
        The view's pixel aperture (rows, cols); (0, 0) is refused.

    Returns
    -------
    float64 ndarray (2,)

    Raises
    ------
    ParameterError
        The default full aperture (0, 0), which gives an empty image in NRSH.
    """
    rows = int(aperture_px[0])
    if rows <= 0:
        raise ParameterError(
            "resize_fun DR needs a pixel aperture: the default full aperture gives NRSH an "
            "empty image (give --aperture RxC)",
            field="resize_fun",
        )
    lam = float(min(wlen))
    p = np.array(_pitches(pixel_pitch))
    z = float(distance_m)
    a1, a2 = rows * p[0], rows * p[1]

    def f(x, y):
        return (x + y) / (lam * math.sqrt(x * x + y * y + z * z))

    b = abs(f(a1 / 2, a2 / 2) - f(-a1 / 2, -a2 / 2))
    rho = np.minimum(b * p / 2, 1.0)
    return p * (rho / p)


def targetres_setup(
    *, shape: tuple[int, int], wlen, pixel_pitch, targetres, distances
) -> tuple[tuple[int, int], np.ndarray]:
    """The aperture and resize ratio of ``targetres`` mode (NRSH ``calcApSizeSimple``).

    Parameters
    ----------
    shape : (int, int)
        [R, C] of the hologram.
    wlen : sequence of float
    pixel_pitch : float or (float, float)
        Paired with (rows, cols).
    targetres : (int, int)
        Requested output size (positive integers).
    distances : sequence of float
        Every view's distance (z_min = min |z|).

    Returns
    -------
    ((int, int), float64 ndarray (2,))
        The pixel aperture every view uses, and the ratio τ·p of the resize.

    Raises
    ------
    ParameterError
        A bad targetres, or z_min below the distance the resolution needs (NRSH's
        "insufficient diffraction" error, with its three suggestions).

    Warns
    -----
    UserWarning
        The aperture exceeds the hologram (clamped).
    """
    t_in = np.asarray(targetres, dtype=np.float64).ravel()
    if t_in.size != 2 or not np.all(t_in > 0) or not np.all(t_in == np.round(t_in)):
        raise ParameterError(
            f"targetres must be integer: two positive integers, got {targetres}",
            field="targetres",
        )
    si = np.asarray(shape, dtype=np.float64)
    p = np.array(_pitches(pixel_pitch))
    lam = float(min(wlen))
    t = np.minimum(si, t_in)
    z_min = float(np.min(np.abs(np.asarray(distances, dtype=np.float64))))
    theta = np.arcsin(np.minimum(lam / (2 * p), 1.0))
    tan = np.tan(theta)
    z_full = np.abs(p * si / 2 / tan)
    z_req = float(np.max(np.abs(p * (si - t) / 2 / tan)))
    if z_min < z_req:
        t_min = np.ceil(np.maximum(z_full - z_min, 0) * tan * 2 / p)
        si_max = t + np.floor(tan * z_min / p)
        raise ParameterError(
            f"insufficient diffraction for targetres {tuple(int(v) for v in t)} at "
            f"z = {z_min:g} m. Change either one: a) Minimal reconstruction distance z to >= "
            f"{z_req:g} m. b) Requested target resolution >= {tuple(int(v) for v in t_min)}. "
            f"c) DH resolution to <= {tuple(int(v) for v in si_max)} px.",
            field="targetres",
        )
    tau = np.minimum(t / si / p, 1 / p)
    if z_min < float(np.max(z_full)):
        ap = si.copy()
    else:
        ap = np.floor((lam * tau * z_min / np.sqrt(4 - lam**2 * tau**2)) / p)
    if np.any(ap > si):
        warnings.warn(
            f"Insufficient hologram resolution of DH ( only {tuple(int(v) for v in si)} "
            f"instead of {tuple(int(v) for v in ap)} )",
            UserWarning,
            stacklevel=2,
        )
        ap = np.minimum(ap, si)
    return (int(ap[0]), int(ap[1])), tau * p
