"""NRSH 13's WUT steps (docs/nrsh_port.md part 2 §6, §7): on-axis → off-axis conversion (B2),
colour alignment and twin filter (3a). Float64, as NRSH."""

from __future__ import annotations

import math

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels.dc_filter import mround


def on_axis_shift(cols: int) -> int:
    """The spectrum shift of the on-axis conversion: mround(C/4) columns (250 → 63).

    Parameters
    ----------
    cols : int

    Returns
    -------
    int
    """
    return mround(cols / 4)


def on_axis_to_off_axis(hologram: np.ndarray) -> np.ndarray:
    """S = fftshift(fft2(X)), rolled right by mround(C/4) columns, X = ifft2(ifftshift(S)).

    Every channel alike; any size (the shift pair is exact for odd sizes too).

    Parameters
    ----------
    hologram : ndarray (R, C) or (R, C, ch)

    Returns
    -------
    complex128 ndarray, same shape
    """
    x = np.asarray(hologram)
    ax = (0, 1)
    s = np.fft.fftshift(np.fft.fft2(x, axes=ax), axes=ax)
    s = np.roll(s, on_axis_shift(x.shape[1]), axis=1)
    return np.fft.ifft2(np.fft.ifftshift(s, axes=ax), axes=ax)


def _even(n: int) -> int:
    return n + (n % 2)


def _pad_to(a: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    pr, pc = shape[0] - a.shape[0], shape[1] - a.shape[1]
    if pr % 2 or pc % 2 or pr < 0 or pc < 0:
        raise ParameterError(
            f"colour alignment needs an even-sized hologram, got {a.shape[0]}x{a.shape[1]} "
            "(NRSH: padarray: PADSIZE must be a vector of non-negative integers)",
            field="shift_yx_r",
        )
    return np.pad(a, ((pr // 2, pr // 2), (pc // 2, pc // 2)))


def _magnify(a: np.ndarray, n: tuple[int, int]) -> np.ndarray:
    s = np.fft.fftshift(np.fft.fft2(a))
    return np.fft.ifft2(np.fft.ifftshift(_pad_to(s, n)))


def _shift(a: np.ndarray, s: tuple[float, float], n: tuple[int, int]) -> np.ndarray:
    """out[i, j] = a[floor((i+1) + q_y N0) − 1, …], q = −s/N (0 outside)."""
    out = np.zeros_like(a)
    src = []
    for ax in range(2):
        q = -s[ax] / n[ax]
        idx = np.floor((np.arange(a.shape[ax]) + 1.0) + q * n[ax]).astype(np.int64) - 1
        src.append(idx)
    ri, ci = src
    okr = (ri >= 0) & (ri < a.shape[0])
    okc = (ci >= 0) & (ci < a.shape[1])
    out[np.ix_(okr, okc)] = a[np.ix_(ri[okr], ci[okc])]
    return out


def alignment_shifts(
    shape: tuple[int, int], wlen, ref_wave_rad: float, pitch: float, shift_r, shift_g
) -> tuple[tuple[float, float], tuple[float, float]]:
    """s_R = ((shift_yx_r·[R, C])/λ0)/r·p and s_G likewise with λ1, in pixels (y, x).

    Parameters
    ----------
    shape : (int, int)
    wlen : sequence of float
    ref_wave_rad : float
    pitch : float
    shift_r, shift_g : (float, float)
        (y, x), metres.

    Returns
    -------
    ((float, float), (float, float))
    """
    rc = np.array(shape, dtype=np.float64)
    s_r = ((np.asarray(shift_r, float) * rc) / wlen[0]) / ref_wave_rad * pitch
    s_g = ((np.asarray(shift_g, float) * rc) / wlen[1]) / ref_wave_rad * pitch
    return (float(s_r[0]), float(s_r[1])), (float(s_g[0]), float(s_g[1]))


def colour_align(
    amplitude: np.ndarray,
    *,
    wlen,
    ref_wave_rad: float,
    pixel_pitch,
    shift_yx_r=(0.0, 0.0),
    shift_yx_g=(0.0, 0.0),
) -> np.ndarray:
    """WUT colour alignment of an (R, C, 3) amplitude (§7.1); other channel counts unchanged.

    Red and green are Fourier-magnified by ≈ λ0/λ2 and λ1/λ2 (spectrum zero-padded to
    N = ceil(λ/λ2·[R, C]) made even, |Re| of the result, no amplitude compensation), blue is
    zero-padded to red's size; red and green are shifted by ≈ +s pixels, then all three are
    cropped to the centre R×C.

    Parameters
    ----------
    amplitude : float ndarray (R, C, 3)
    wlen : sequence of 3 float
    ref_wave_rad : float
    pixel_pitch : float or sequence
        One value (two different values are refused, as NRSH fails on them).
    shift_yx_r, shift_yx_g : (float, float)
        (y, x) in metres.

    Returns
    -------
    float64 ndarray (R, C, 3)

    Raises
    ------
    ParameterError
        Two pitch values, or odd sizes.
    """
    a = np.asarray(amplitude, dtype=np.float64)
    if a.ndim != 3 or a.shape[2] != 3:
        return a
    p = np.atleast_1d(np.asarray(pixel_pitch, dtype=np.float64))
    if p.size > 1 and not np.all(p == p[0]):
        raise ParameterError(
            "colour alignment needs one pixel pitch, got two values "
            f"{tuple(p.tolist())} (NRSH: operator *: nonconformant arguments)",
            field="pixel_pitch",
        )
    r, c = a.shape[:2]
    s_r, s_g = alignment_shifts((r, c), wlen, ref_wave_rad, float(p[0]), shift_yx_r, shift_yx_g)
    n_r = tuple(_even(math.ceil(wlen[0] / wlen[2] * v)) for v in (r, c))
    n_g = tuple(_even(math.ceil(wlen[1] / wlen[2] * v)) for v in (r, c))
    red = np.abs(np.real(_magnify(a[:, :, 0], n_r)))
    green = np.abs(np.real(_pad_to(_magnify(a[:, :, 1], n_g), n_r)))
    blue = _pad_to(a[:, :, 2], n_r)
    red, green = _shift(red, s_r, n_r), _shift(green, s_g, n_r)
    r0, c0 = n_r[0] // 2 - r // 2, n_r[1] // 2 - c // 2
    return np.stack([x[r0 : r0 + r, c0 : c0 + c] for x in (red, green, blue)], axis=2)


def check_img_flt(img_flt: str) -> str:
    """``img_flt`` as NRSH validates it: '', R or L (case-insensitive).

    Parameters
    ----------
    img_flt : str

    Returns
    -------
    str
        '', 'R' or 'L'.

    Raises
    ------
    ParameterError
        "Error in nrsh: expected img_flt to be R or L. "
    """
    v = str(img_flt or "").upper()
    if v not in ("", "R", "L"):
        raise ParameterError(
            f"Error in nrsh: expected img_flt to be R or L (got {img_flt!r})", field="img_flt"
        )
    return v


def twin_filter(amplitude: np.ndarray, img_flt: str) -> np.ndarray:
    """Keep one half of the columns (§7.2): h = mround(C/2); R keeps 0…h−1, L keeps h…C−1.

    Parameters
    ----------
    amplitude : ndarray (R, C[, ch])
    img_flt : str
        '', R or L.

    Returns
    -------
    ndarray
        A view of the kept columns ('' returns the input).
    """
    v = check_img_flt(img_flt)
    h = mround(amplitude.shape[1] / 2)
    if v == "R":
        return amplitude[:, :h]
    if v == "L":
        return amplitude[:, h:]
    return amplitude
