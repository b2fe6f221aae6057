"""The per-axis plan of the fast engine's perspective views (docs/fast_engine.md).

:func:`residual_transfer` is the non-paraxial part T_res = T / T_quad(z) of the ASM;
:func:`axis_plan` sizes one axis of the split transform: the directions whose light can
land in the image, the best-fit Fresnel distance z_e, the G array, the band, the coarse
grid, the chirp and the interpolation onto the output cells.
"""

from __future__ import annotations

import math

import numpy as np

from hol2lfd_qt.optics.engines import sampling as sm
from hol2lfd_qt.optics.kernels.backend import fast_len

#: Fresnel output bin spacing as a fraction of the output cell (at most)
_BIN = 1.0


def residual_transfer(
    shape: tuple[int, int],
    pitch: tuple[float, float],
    *,
    wavelength_m: float,
    distance_m: float,
    centred: bool = False,
) -> np.ndarray:
    """T_res = T / T_quad, the non-paraxial part of the ASM, in FFT order (or centred).

    T = exp(−i2πz·sqrt(1/λ² − f²)) (NRSH's sign), T_quad = exp(−i2πz/λ)·exp(iπλz f²);
    the phase −2πz(kz − 1/λ + λf²/2) = 2πz/λ · u²/(2(1 + sqrt(1 − u))²), u = λ²f², is
    evaluated in float64 in that cancellation-free form.

    Parameters
    ----------
    shape : (Ny, Nx)
        Grid size.
    pitch : (px, py)
        Sample spacing, metres.
    wavelength_m, distance_m : float
        λ and z, metres.
    centred : bool
        Signed bin k at index k + N/2 (``np.fft.fftshift`` of the FFT-order array, to the
        bit: each entry is computed from its own frequency, only the order differs).

    Returns
    -------
    complex64 ndarray (Ny, Nx)
        Evanescent entries 0.
    """
    ny, nx = shape
    px, py = pitch
    lam, z = float(wavelength_m), float(distance_m)
    order = np.fft.fftshift if centred else (lambda f: f)
    fx2 = (lam * order(np.fft.fftfreq(nx, px))) ** 2
    fy2 = (lam * order(np.fft.fftfreq(ny, py))) ** 2
    out = np.empty((ny, nx), dtype=np.complex64)
    k = 2 * np.pi * z / lam
    for r0 in range(0, ny, 256):  # row blocks keep the float64 temporaries small
        u = fx2[None, :] + fy2[r0 : r0 + 256, None]
        ok = u < 1
        r = np.sqrt(np.where(ok, 1 - u, 0.0))
        phase = np.mod(k * u * u / (2 * (1 + r) ** 2), 2 * np.pi).astype(np.float32)
        blk = np.empty(phase.shape, dtype=np.complex64)
        np.cos(phase, out=blk.real)
        np.sin(phase, out=blk.imag)
        blk[~ok] = 0
        out[r0 : r0 + 256] = blk
    return out


def _directions(i0, i1, n, pitch, lam, z, mg):
    """Kept direction sines along one axis: (s_lo, s_hi) with the taper, (si_lo, si_hi)
    fully kept — the directions whose light lands within the image ± the margin."""
    xs = np.array([i0, i1]) * pitch
    xo = np.array([-0.5 - 2 * mg, n - 0.5 + 2 * mg]) * pitch
    t_ends = [(xs[0] - xo[1]) / z, (xs[1] - xo[0]) / z]
    t_in = [(xs[0] - (n - 0.5 + mg) * pitch) / z, (xs[1] - (-0.5 - mg) * pitch) / z]
    nyq = lam / (2 * pitch)
    s_lo, s_hi = max(sm.sin_of_tan(min(t_ends)), -nyq), min(sm.sin_of_tan(max(t_ends)), nyq)
    si_lo = max(sm.sin_of_tan(min(t_in)), s_lo)
    si_hi = min(sm.sin_of_tan(max(t_in)), s_hi)
    return s_lo, s_hi, si_lo, si_hi


def _fresnel_distance(s_lo, s_hi, z, to2):
    """(z_e, s, t): the slope of the best straight-line fit of the landing z·t(s) over the
    kept directions (flat and oblique), so the residual displaces each direction by the
    least possible, d(s) = z_e·s − z·t(s)."""
    ss = np.linspace(s_lo, s_hi, 65)
    c_flat = np.maximum(1 - ss * ss, 1e-6)
    c_obl = np.maximum((1 - ss * ss) / (1 + to2), 1e-6)
    tt = np.concatenate([ss / np.sqrt(c_flat), ss / np.sqrt(c_obl)])
    s2 = np.concatenate([ss, ss])
    factors = np.linspace(0.8, 1.8, 101)
    spans = np.ptp(factors[:, None] * z * s2[None, :] - z * tt[None, :], axis=1)
    return float(factors[int(np.argmin(spans))] * z), s2, tt


def axis_plan(*, n, i0, i1, pitch, lam, z, other, n_out, cell_px, min_n=0) -> dict:
    """Per-axis plan of the split transform (index units).

    Parameters
    ----------
    n : int
        Image samples along the axis.
    i0, i1 : int
        First and last window index.
    pitch, lam, z : float
        Hologram pitch, wavelength and distance, metres.
    other : (float, float)
        (t_lo, t_hi) tangent range of the other axis (obliquity).
    n_out : int
        Output cells.
    cell_px : float
        Fresnel output spacing wanted for this colour, fine pixels.
    min_n : int
        Smallest G array size (the arrays only grow within an engine).

    Returns
    -------
    dict
        N (G size), base, k_lo, nb (band bins), weights, Nb (coarse grid), p_b, chirp,
        interp (k0, k1, w), z_e.
    """
    width = i1 - i0 + 1
    mg = max(8.0, 0.01 * n)  # landing margin (pixels) beyond the image, and its taper
    s_lo, s_hi, si_lo, si_hi = _directions(i0, i1, n, pitch, lam, z, mg)
    to2 = max(other[0] ** 2, other[1] ** 2)
    z_e, s2, tt = _fresnel_distance(s_lo, s_hi, z, to2)
    ring = 32 + 0.1 * width
    d = (z_e * s2 - z * tt) / pitch
    lo = i0 + min(float(d.min()), 0.0) - ring
    hi = i1 + max(float(d.max()), 0.0) + ring
    support = hi - lo + 1
    az_e = abs(z_e)
    n_g = max(support, lam * az_e / (_BIN * cell_px * pitch * pitch), width + 2 * ring)
    n_g = max(fast_len(sm.round_up(int(math.ceil(n_g)), 128)), int(min_n))
    base = int(math.floor(lo - (n_g - support) / 2))
    p_g = n_g * pitch
    k_lo = int(math.ceil(s_lo * p_g / lam))
    nb = min(int(math.floor(s_hi * p_g / lam)) - k_lo + 1, n_g)
    fk = (k_lo + np.arange(nb)) / p_g
    weights = sm.soft_band(fk * lam, si_lo, si_hi, si_lo - s_lo, s_hi - si_hi) * np.exp(
        1j * np.pi * lam * (z - z_e) * fk * fk
    ).astype(np.complex64)

    def t_of(s, oblique):
        c2 = (1 - s * s) / (1 + to2) if oblique else 1 - s * s
        return s / math.sqrt(max(c2, 1e-6))

    # light lies within the image ± e (margins, the aperture width, obliquity); the
    # Fresnel output period λ|z|/p_b must exceed n + e so nothing wraps into the image
    obl = max(abs(z * (t_of(s, True) - t_of(s, False)) / pitch) for s in (s_lo, s_hi))
    e = 2 * mg + width + obl + 2
    n_b = fast_len(max(nb, (n + e) * pitch * p_g / (lam * az_e)))
    p_b = p_g / n_b
    lo_u = (lo - base) * pitch
    u = np.arange(n_b) * p_b
    u_true = lo_u + np.mod(u - lo_u, p_g)
    c_u = (0.5 * (i0 + i1) - base) * pitch
    chirp = np.exp(-1j * np.pi * (u_true - c_u) ** 2 / (lam * z_e)).astype(np.complex64)
    x_out = -0.5 + (np.arange(n_out) + 0.5) * (n / n_out)
    k = (x_out - 0.5 * (i0 + i1)) * pitch * p_g / (lam * z_e) + k_lo
    return {
        "N": n_g,
        "base": base,
        "k_lo": k_lo,
        "nb": nb,
        "weights": weights,
        "Nb": n_b,
        "p_b": p_b,
        "chirp": chirp,
        "interp": sm.lin_weights(k, n_b),
        "z_e": z_e,
    }
