"""Propagation kernels of NRSH 13: ASM, single-FFT Fresnel, Fourier-Fresnel.

Every function works on one 2-D complex64 channel (row 0 top, x right) and returns
complex64. The ASM reproduces NRSH step by step (docs/nrsh_port.md, "What is reproduced")
but computes it fast:

* scipy.fft with ``workers`` and ``overwrite_x`` on one work array (in place);
* the transfer function is built once per (shape, pitch, wavelength, distance, precision)
  and cached (:func:`asm_transfer`, in :mod:`transfer`), already in FFT order, so no fftshift is ever applied
  to a full array: NRSH's ifftshift of its centred frequency grid is done on the 1-D
  frequency vectors;
* pruned separable FFTs: with zero padding (or an aperture) most columns of the work
  array are zero, so the forward column pass only transforms the columns that hold data,
  and the inverse column pass only the columns that survive the crop; the row passes
  (contiguous in memory, the cheaper direction) run over every row. Same numbers as a
  full 2-D FFT (floating-point rounding aside).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hol2lfd_qt.optics.kernels.aperture import hann2d
from hol2lfd_qt.optics.kernels.backend import fft
from hol2lfd_qt.optics.kernels.transfer import (  # noqa: F401  (re-exported)
    _build_asm,
    _even,
    asm_transfer,
    asm_transfer_quarter,
    cache_info,
    clear_cache,
    multiply_transfer,
    nrsh_frequencies,
)
from hol2lfd_qt.progress import drive


def asm_padded_shape(shape: tuple[int, int], zero_pad: bool) -> tuple[int, int]:
    """The ASM's array size: twice the field's with ``zero_pad``, else the field's.

    Parameters
    ----------
    shape : (int, int)
        (rows, cols).
    zero_pad : bool
        NRSH's zero padding to twice the size.

    Returns
    -------
    (int, int)
        (Ny, Nx).
    """
    h, w = shape
    return (2 * h, 2 * w) if zero_pad else (h, w)


def asm_offset(shape: tuple[int, int], zero_pad: bool) -> tuple[int, int]:
    """Row/column where the H×W field starts inside the padded array (H/2, W/2).

    Parameters
    ----------
    shape : (int, int)
        (rows, cols).
    zero_pad : bool
        NRSH's zero padding to twice the size.

    Returns
    -------
    (int, int)
        (row, col).
    """
    h, w = shape
    return (h // 2, w // 2) if zero_pad else (0, 0)


def _place_masked(
    work: np.ndarray, field: np.ndarray, offset: tuple[int, int], window, apod: bool
) -> tuple[int, int]:
    """Copy ``field`` (only its aperture window, Hann-weighted with ``apod``) into the
    zeroed ``work`` at ``offset``; returns the field's [first, last + 1) columns holding
    data."""
    h, w = field.shape
    oy, ox = offset
    if window is None:
        work[oy : oy + h, ox : ox + w] = field
        return 0, w
    r0, r1 = window.first_row, window.last_row + 1
    c0, c1 = window.first_col, window.last_col + 1
    dst = work[oy + r0 : oy + r1, ox + c0 : ox + c1]
    dst[...] = field[r0:r1, c0:c1]
    if apod:
        dst *= hann2d(r1 - r0, c1 - c0)
    return c0, c1


def asm_steps(
    field: np.ndarray,
    *,
    pitch: tuple[float, float],
    wavelength_m: float,
    distance_m: float,
    zero_pad: bool = False,
    float64_phase: bool = False,
    window=None,
    apod: bool = False,
    check: Callable[[], None] | None = None,
    work: np.ndarray | None = None,
    copy: bool = True,
    literal: bool = False,
    band: tuple[np.ndarray, np.ndarray] | None = None,
):
    """ASM propagation as a generator of step names, returning the propagated field.

    Yields ``"fft"``, ``"multiply"``, ``"ifft"`` after each step (so a caller can check
    for cancel between FFT steps) and returns the complex64 (H, W) result.

    Parameters
    ----------
    field : complex64 (H, W)
        The hologram channel; not modified.
    window : aperture.Window or None
        Synthetic aperture: the field is zeroed outside it (Hann-weighted inside with
        ``apod``) while it is copied into the work array, and the row pass of the forward
        FFT skips the rows outside it (known zeros). ``None``: the whole field.
    check : callable or None
        Called before each step (e.g. ``cancel.check``).
    work : complex64 array of the padded shape or None
        Scratch array to reuse (overwritten).
    copy : bool
        ``False`` returns a view into ``work`` (valid until ``work`` is reused).
    literal : bool
        Run it as NRSH does, nothing pruned or kept (:func:`_asm_literal`; ``work`` and
        ``copy`` are ignored), optionally × a separable spectrum mask ``band`` = (row
        weights, column weights) in FFT order.

    Yields
    ------
    str
        Step names; the generator returns the complex64 (H, W) field at z.
    """
    if literal:
        return (
            yield from _asm_literal(
                field,
                pitch=pitch,
                wavelength_m=wavelength_m,
                distance_m=distance_m,
                zero_pad=zero_pad,
                float64_phase=float64_phase,
                window=window,
                apod=apod,
                band=band,
                check=check,
            )
        )
    if band is not None:
        raise ValueError("a spectrum mask (band) needs literal=True")
    return (
        yield from _asm_pruned(
            field,
            pitch=pitch,
            wavelength_m=wavelength_m,
            distance_m=distance_m,
            zero_pad=zero_pad,
            float64_phase=float64_phase,
            window=window,
            apod=apod,
            check=check,
            work=work,
            copy=copy,
        )
    )


def _asm_pruned(
    field, *, pitch, wavelength_m, distance_m, zero_pad, float64_phase, window, apod, check,
    work, copy,
):  # fmt: skip
    """The generator behind ``asm_steps`` (not literal): pruned passes, cached T."""
    h, w = field.shape
    if distance_m == 0:
        return field.astype(np.complex64, copy=True)
    ph, pw = asm_padded_shape((h, w), zero_pad)
    oy, ox = asm_offset((h, w), zero_pad)
    if work is None or work.shape != (ph, pw) or work.dtype != np.complex64:
        work = np.zeros((ph, pw), dtype=np.complex64)
    else:
        work.fill(0)
    c0, c1 = _place_masked(work, field, (oy, ox), window, apod)
    # build (or fetch) the transfer function before the FFTs, so a cold build is a step
    (asm_transfer_quarter if _even(ph, pw) else asm_transfer)(
        (ph, pw),
        pitch,
        wavelength_m=wavelength_m,
        distance_m=distance_m,
        float64_phase=float64_phase,
    )
    if check:
        check()
    # Forward: the column pass only over the columns holding data (the others are zero
    # and stay zero), then the (contiguous, cheaper) row pass over every row.
    fft(work[:, ox + c0 : ox + c1], (0,))
    fft(work, (1,))
    yield "fft"
    if check:
        check()
    multiply_transfer(
        work, pitch, wavelength_m=wavelength_m, distance_m=distance_m, float64_phase=float64_phase
    )
    yield "multiply"
    if check:
        check()
    # Inverse: the row pass over every row, then the column pass only over the columns
    # that survive the crop.
    fft(work, (1,), inverse=True)
    crop = work[:, ox : ox + w]
    fft(crop, (0,), inverse=True)
    out = crop[oy : oy + h]
    if copy:
        out = np.array(out, dtype=np.complex64, copy=True)
    yield "ifft"
    return out


def _asm_literal(
    field, *, pitch, wavelength_m, distance_m, zero_pad, float64_phase, window, apod, band, check
):
    """ASM exactly as NRSH runs it, with nothing saved between calls (the generator
    behind ``asm_steps(..., literal=True)``): the masked field in a fresh zero-padded array, a full 2-D FFT,
    the transfer function built afresh (no cache), optionally × a separable spectrum mask
    ``band`` = (row weights, column weights) in FFT order (the physical orthographic view
    done the naive way), a full 2-D inverse FFT, the crop. No pruned passes, no cache, no
    use of the transfer function's symmetry (NRSH evaluates it on the whole grid). The
    numbers equal the pruned path to float rounding; this is the benchmarks' cost baseline.
    """
    h, w = field.shape
    if distance_m == 0 and band is None:
        return field.astype(np.complex64, copy=True)
    ph, pw = asm_padded_shape((h, w), zero_pad)
    oy, ox = asm_offset((h, w), zero_pad)
    work = np.zeros((ph, pw), dtype=np.complex64)
    _place_masked(work, field, (oy, ox), window, apod)
    if check:
        check()
    fft(work, (0, 1))
    yield "fft"
    if check:
        check()
    if distance_m != 0:  # on the whole grid, as NRSH builds it on every call
        dt = np.float64 if float64_phase else np.float32
        work *= _build_asm(
            nrsh_frequencies(pw, pitch[0], dtype=dt),
            nrsh_frequencies(ph, pitch[1], dtype=dt),
            float(wavelength_m),
            float(distance_m),
            bool(float64_phase),
        )
    if band is not None:
        work *= band[0][:, None]
        work *= band[1][None, :]
    yield "multiply"
    if check:
        check()
    fft(work, (0, 1), inverse=True)
    out = np.array(work[oy : oy + h, ox : ox + w], copy=True)
    yield "ifft"
    return out


def asm(field: np.ndarray, **kw) -> np.ndarray:
    """ASM propagation of one channel (see :func:`asm_steps` for the parameters).

    Parameters
    ----------
    field : complex64 ndarray (H, W)
        One colour's field.
    **kw : keyword arguments
        Those of asm_steps.

    Returns
    -------
    complex64 ndarray (H, W)
        The field at z.
    """
    return drive(asm_steps(field, **kw))


def asm_inverse(
    field: np.ndarray, *, pitch, wavelength_m: float, distance_m: float, float64_phase: bool = True
) -> np.ndarray:
    """Unpadded ASM by −z: the exact inverse of the unpadded forward ASM on the
    propagating band (used to check the propagator).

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
    float64_phase : bool
        Build the transfer function's phase in float64.

    Returns
    -------
    complex64 ndarray (H, W)
        The field at −z.
    """
    return asm(
        field,
        pitch=pitch,
        wavelength_m=wavelength_m,
        distance_m=-distance_m,
        zero_pad=False,
        float64_phase=float64_phase,
    )


def resample_amplitude(
    a: np.ndarray,
    *,
    from_pitch: tuple[float, float],
    to_pitch: tuple[float, float],
    shape: tuple[int, int],
) -> np.ndarray:
    """Bilinear resampling of a centred image onto a centred grid of ``shape``/``to_pitch``.

    Sample (r, c) sits at x = (c − W/2)·p_x, y = (H/2 − r)·p_y on both grids; points
    outside the source are 0.

    Parameters
    ----------
    a : float ndarray (H, W)
        The image.
    from_pitch : (float, float)
        Its (px, py), metres.
    to_pitch : (float, float)
        The grid's (px, py), metres.
    shape : (int, int)
        The grid's (rows, cols).

    Returns
    -------
    float32 ndarray
        The resampled image, of shape.
    """
    from scipy.ndimage import map_coordinates

    h, w = a.shape
    nh, nw = shape
    cols = (np.arange(nw) - nw // 2) * (to_pitch[0] / from_pitch[0]) + w // 2
    rows = (np.arange(nh) - nh // 2) * (to_pitch[1] / from_pitch[1]) + h // 2
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    return map_coordinates(
        a.astype(np.float32), [rr, cc], order=1, mode="constant", cval=0.0
    ).astype(np.float32)


def spectrum_bins(n: int, lo: int, hi: int) -> np.ndarray:
    """FFT-order indices of the centred bins lo..hi (inclusive) of an n-point spectrum.

    The centred spectrum is fftshift(fft(x)): centred index i holds FFT bin
    (i − n//2) mod n. Used to fold NRSH's fftshifts into index arithmetic.

    Parameters
    ----------
    n : int
        Spectrum length.
    lo : int
        First centred index.
    hi : int
        Last centred index.

    Returns
    -------
    int ndarray
        The FFT-order indices.
    """
    return (np.arange(lo, hi + 1) - n // 2) % n


def check_even(shape: tuple[int, int]) -> bool:
    """Whether both sizes are even (the transfer function's mirror symmetry holds).

    Parameters
    ----------
    shape : (int, int)
        (rows, cols).

    Returns
    -------
    bool
        Both even.
    """
    return shape[0] % 2 == 0 and shape[1] % 2 == 0


def nyquist(pitch_m: float) -> float:
    """The Nyquist frequency 1/(2p) of a pitch.

    Parameters
    ----------
    pitch_m : float
        Sample spacing, metres.

    Returns
    -------
    float
        1/m.
    """
    return 1.0 / (2.0 * pitch_m)


__all__ = [
    "asm",
    "asm_steps",
    "asm_transfer",
    "asm_inverse",
    "clear_cache",
    "cache_info",
    "nrsh_frequencies",
    "resample_amplitude",
    "spectrum_bins",
]
