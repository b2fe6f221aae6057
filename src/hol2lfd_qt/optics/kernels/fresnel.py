"""Single-FFT Fresnel and Fourier-Fresnel kernels of NRSH (docs/nrsh_port.md).

Both work on one 2-D complex64 channel (row 0 top, x right) and return complex64; their
chirp kernels are kept in the shared transfer-function cache
(:data:`~hol2lfd_qt.optics.kernels.cache.TRANSFER`).
"""

from __future__ import annotations

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels.backend import fft, fft2_copy
from hol2lfd_qt.optics.kernels.cache import TRANSFER
from hol2lfd_qt.optics.kernels.propagation import check_even


def _centred_coords(n: int, pitch_m: float) -> np.ndarray:
    return (np.arange(n) - n // 2) * pitch_m


def fresnel_output_pitch(
    shape: tuple[int, int],
    pitch: tuple[float, float],
    *,
    wavelength_m: float,
    distance_m: float,
    zero_pad: bool = False,
) -> tuple[float, float]:
    """Output pitch of the single-FFT Fresnel transform, λ|z|/(N p) per axis.

    With ``zero_pad`` the Fourier crop back to N samples doubles it (2λ|z|/(N p)).

    Parameters
    ----------
    shape : (int, int)
        (rows, cols).
    pitch : (float, float)
        (px, py) sample spacing, metres.
    wavelength_m : float
        λ, metres.
    distance_m : float
        Reconstruction distance z, metres.
    zero_pad : bool
        NRSH's zero padding to twice the size.

    Returns
    -------
    (float, float)
        (px, py) of the output, metres.
    """
    h, w = shape
    f = 2.0 if zero_pad else 1.0
    return (
        f * wavelength_m * abs(distance_m) / (w * pitch[0]),
        f * wavelength_m * abs(distance_m) / (h * pitch[1]),
    )


def _chirp(
    h: int, w: int, px: float, py: float, lam: float, z: float | None, *, shift: bool = False
) -> np.ndarray:
    """exp(−i k (X² + Y²)/(2z)) on centred coordinates, complex64 (float64 phase).

    ``z=None``: no chirp (ones). ``shift``: times (−1)^(r+c), which for even sizes turns
    fft2 into fftshift∘fft2 and ifft2 into ifftshift∘ifft2 (shift theorem), so the output
    shift costs nothing. Separable, built from two 1-D factors.
    """
    k = 2 * np.pi / lam
    x = _centred_coords(w, px)
    y = _centred_coords(h, py)
    if z is None:
        cx = np.ones(w, np.complex128)
        cy = np.ones(h, np.complex128)
    else:
        cx = np.exp(-1j * k * x * x / (2 * z))
        cy = np.exp(-1j * k * y * y / (2 * z))
    if shift:
        cx[1::2] *= -1
        cy[1::2] *= -1
    return (cy[:, None] * cx[None, :]).astype(np.complex64)


def _kernel(kind: str, h: int, w: int, px: float, py: float, lam: float, z, shift: bool):
    """Cached read-only chirp kernels (key: kind, shape, pitch, λ, z, shift)."""
    key = (
        kind,
        h,
        w,
        float(px),
        float(py),
        float(lam),
        None if z is None else float(z),
        bool(shift),
    )
    return TRANSFER.get_or_build(key, lambda: _chirp(h, w, px, py, lam, z, shift=shift))


def _fourier_resize(u: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Fourier interpolation/cropping of a complex field to ``shape`` (same extent)."""
    h, w = u.shape
    nh, nw = shape
    s = np.fft.fftshift(fft2_copy(u))
    out = np.zeros((nh, nw), dtype=np.complex64)
    ch, cw = min(h, nh), min(w, nw)
    si, sj = h // 2 - ch // 2, w // 2 - cw // 2
    oi, oj = nh // 2 - ch // 2, nw // 2 - cw // 2
    out[oi : oi + ch, oj : oj + cw] = s[si : si + ch, sj : sj + cw]
    res = fft(np.fft.ifftshift(out), (0, 1), inverse=True)
    res *= np.float32(nh * nw / (h * w))
    return res


def fresnel(
    field: np.ndarray,
    *,
    pitch: tuple[float, float],
    wavelength_m: float,
    distance_m: float,
    zero_pad: bool = False,
) -> np.ndarray:
    """Single-FFT Fresnel transform in the convention consistent with the ASM.

    U = ifftshift(ifft2(u · exp(−i k (X² + Y²)/(2z)))) on centred coordinates
    x = (−W/2 … W/2−1)·p: a BCOM hologram focuses at +z and a point at +x appears at +x,
    as with the ASM (the convention of the kernel NRSH's shipped Fresnel configs use; see
    docs/nrsh_port.md). Output pitch λ|z|/(N p) (:func:`fresnel_output_pitch`).

    With ``zero_pad``: Fourier-interpolate to 2× samples (pitch/2), multiply by the
    aliasing mask |X|/sqrt(X²+Y²+z²) < λ/(2p) (and the same for Y), transform, and
    Fourier-crop back to H×W.

    Parameters
    ----------
    field : complex64 ndarray (H, W)
        One colour's field.
    pitch : (float, float)
        (px, py) sample spacing, metres.
    wavelength_m : float
        λ, metres.
    distance_m : float
        Reconstruction distance z, metres.
    zero_pad : bool
        NRSH's zero padding to twice the size.

    Returns
    -------
    complex64 ndarray
        The field at z (twice the size with zero_pad, cropped as NRSH does).
    """
    h, w = field.shape
    if distance_m == 0:
        return field.astype(np.complex64, copy=True)
    px, py = pitch
    lam, z = float(wavelength_m), float(distance_m)
    if zero_pad:
        u = _fourier_resize(field, (2 * h, 2 * w))
        px2, py2 = px / 2, py / 2
        even = check_even((2 * h, 2 * w))
        u *= _kernel("fresnel", 2 * h, 2 * w, px2, py2, lam, z, even)
        x = _centred_coords(2 * w, px2)[None, :]
        y = _centred_coords(2 * h, py2)[:, None]
        r = np.sqrt(x * x + y * y + z * z)
        u *= (np.abs(x) / r < lam / (2 * px)) & (np.abs(y) / r < lam / (2 * py))
        big = fft(u, (0, 1), inverse=True)
        if not even:
            big = np.fft.ifftshift(big)
        return _fourier_resize(big.astype(np.complex64, copy=False), (h, w))
    even = check_even((h, w))
    u = field * _kernel("fresnel", h, w, px, py, lam, z, even)
    out = fft(u.astype(np.complex64, copy=False), (0, 1), inverse=True)
    if not even:  # odd sizes: the explicit shift (the checkerboard trick needs even N)
        out = np.fft.ifftshift(out)
    return out.astype(np.complex64, copy=False)


def fourier_fresnel(
    field: np.ndarray,
    *,
    pitch: tuple[float, float],
    wavelength_m: float,
    distance_m: float,
    ref_wave_rad: float,
) -> np.ndarray:
    """NRSH's Fourier-Fresnel reconstruction of a Fourier hologram.

    If z ≠ r (``ref_wave_rad``): z_eff = r·z/(r − z) and the field is multiplied by
    exp(−i k (X²+Y²)/(2 z_eff)); then fftshift(fft2(·)). Odd sizes lose their last
    row/column. Output pitch λ|z|/(N p).

    Parameters
    ----------
    field : complex64 ndarray (H, W)
        One colour's field.
    pitch : (float, float)
        (px, py) sample spacing, metres.
    wavelength_m : float
        λ, metres.
    distance_m : float
        Reconstruction distance z, metres.
    ref_wave_rad : float
        The reference wave's tilt, radians (NRSH's ref_wave_rad).

    Returns
    -------
    complex64 ndarray (H, W)
        The reconstruction.
    """
    h, w = field.shape
    u = field[: h - (h % 2), : w - (w % 2)].astype(np.complex64, copy=True)
    h, w = u.shape
    z, r = float(distance_m), float(ref_wave_rad)
    if z == 0:
        raise ParameterError("Fourier-Fresnel needs a non-zero distance", field="distance_m")
    z_eff = None if z == r else r * z / (r - z)
    # sizes are even here: fftshift(fft2(·)) = fft2(· × (−1)^(r+c)), folded into the kernel
    u *= _kernel("fourier-fresnel", h, w, pitch[0], pitch[1], float(wavelength_m), z_eff, True)
    return fft(u, (0, 1))
