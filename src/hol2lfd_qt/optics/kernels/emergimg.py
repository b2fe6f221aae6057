"""The Fresnel kernel NRSH 13 uses for EmergImg holograms (docs/nrsh_port.md part 2 §11). Float64.

The kernel receives z' = −z. Forward: U = ifftshift(ifft2((−i/(λz'))·exp(i k F/(2z'))·X)),
F = x² + y² on the grid x = −W·p/2 + j·p; inverse (complex mode): U =
(−(λz')/i)·exp(−i k F/(2z'))·fft2(fftshift(X)). With ``zero_pad`` the field is first
Fourier-interpolated to twice the samples at half the pitch (``fourierpadcrop``), masked by
fftshift(M) (M the aliasing mask), and Fourier-cropped back.
"""

from __future__ import annotations

import math

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels.dc_filter import mround

AX = (0, 1)


def _centre_pad(s: np.ndarray, d: tuple[int, int]) -> np.ndarray:
    out = np.zeros(d, dtype=s.dtype)
    r0 = 0 if d[0] == 1 else (d[0] - s.shape[0]) // 2
    c0 = 0 if d[1] == 1 else (d[1] - s.shape[1]) // 2
    out[r0 : r0 + s.shape[0], c0 : c0 + s.shape[1]] = s
    return out


def _centre_crop(s: np.ndarray, d: tuple[int, int]) -> np.ndarray:
    r0, c0 = (s.shape[0] - d[0]) // 2, (s.shape[1] - d[1]) // 2
    return s[r0 : r0 + d[0], c0 : c0 + d[1]]


def fourierpadcrop(x: np.ndarray, f: float) -> np.ndarray:
    """NRSH's ``fourierpadcrop``: Fourier interpolation by f (> 1) or decimation (< 1), times
    the single factor f (f < 1: the input is scaled by f before the crop).

    Parameters
    ----------
    x : complex ndarray (H, W)
    f : float
        2 or ½ here; the new size is mround(f·[H, W]).

    Returns
    -------
    complex128 ndarray
    """

    d = (mround(f * x.shape[0]), mround(f * x.shape[1]))
    src = x if f > 1 else x * f
    s = np.fft.fftshift(np.fft.fft2(np.fft.ifftshift(src)))
    s = _centre_pad(s, d) if f > 1 else _centre_crop(s, d)
    out = np.fft.fftshift(np.fft.ifft2(np.fft.ifftshift(s)))
    return out * f if f > 1 else out


def _grid(shape: tuple[int, int], p: float) -> tuple[np.ndarray, np.ndarray]:
    h, w = shape
    x = -w * p / 2 + np.arange(w) * p
    y = -h * p / 2 + np.arange(h) * p
    return x[None, :], y[:, None]


def emergimg_fresnel(
    field: np.ndarray,
    *,
    pixel_pitch,
    wavelength_m: float,
    distance_m: float,
    zero_pad: bool = False,
    inverse: bool = False,
) -> np.ndarray:
    """One channel through NRSH's EmergImg Fresnel kernel (z' = −distance_m).

    Parameters
    ----------
    field : complex ndarray (H, W)
    pixel_pitch : float or sequence
        One value (two different values fail in NRSH: refused).
    wavelength_m : float
    distance_m : float
        The user distance z.
    zero_pad : bool
    inverse : bool
        Complex mode's ``direction`` inverse.

    Returns
    -------
    complex128 ndarray (H, W)

    Raises
    ------
    ParameterError
        Two different pitch values.
    """
    pp = np.atleast_1d(np.asarray(pixel_pitch, dtype=np.float64))
    if pp.size > 1 and not np.all(pp == pp[0]):
        raise ParameterError(
            f"the EmergImg Fresnel kernel needs one pixel pitch, got {tuple(pp.tolist())} "
            "(NRSH fails with a size mismatch)",
            field="pixel_pitch",
        )
    p = float(pp[0])
    lam, zp = float(wavelength_m), -float(distance_m)
    x = np.asarray(field, dtype=np.complex128)
    if abs(zp) <= float(np.finfo(np.float32).eps):
        return x.copy()
    if zero_pad:
        p /= 2
        x = fourierpadcrop(x, 2)
    gx, gy = _grid(x.shape, p)
    big_f = gx * gx + gy * gy
    k = 2 * math.pi / lam
    if not inverse:
        u = (-1j / (lam * zp)) * np.exp(1j * k * big_f / (2 * zp)) * x
    else:
        u = (
            (-(lam * zp) / 1j)
            * np.exp(-1j * k * big_f / (2 * zp))
            * np.fft.fft2(np.fft.fftshift(x))
        )
    if zero_pad:
        r = np.sqrt(big_f + zp * zp)
        lim = lam / (2 * p)
        m = (np.abs(gx) / r < lim) & (np.abs(gy) / r < lim)
        u = u * np.fft.fftshift(m)
    if not inverse:
        u = np.fft.ifftshift(np.fft.ifft2(u))
    if zero_pad:
        u = fourierpadcrop(u, 0.5)
    return u
