"""Synthetic apertures with NRSH 13's exact index rules (docs/nrsh_port.md, "What is reproduced").

Two modes:

* **angle mode** (what Hol2LFD uses): a square window in the hologram plane centred
  ``|z|·tan h`` right of and ``|z|·tan v`` above the centre, half-width ``|z|·tan a``;
* **pixel mode**: a window of ``(h_px, w_px)`` samples sliding between the hologram edges
  with ``h, v`` in [−1, 1].

NRSH works with 1-based inclusive indices; :class:`Window` stores 0-based inclusive ones
(``first_row … last_row``), so ``field[w.first_row:w.last_row + 1]`` is the window. The
physical orthographic view model selects a band of spatial frequencies instead; its
validity rule is :func:`band_limits` / :func:`orthographic_valid`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.fields import FIELDS, check


@dataclass(frozen=True)
class Window:
    """A rectangular aperture in array indices, 0-based and inclusive.

    ``valid`` is NRSH's out-of-bounds verdict; ``reason`` says why not (empty when valid).
    ``warning`` carries NRSH's "row/column count mismatch" warning, if any. ``one_based``
    keeps NRSH's own (first_row, last_row, first_col, last_col) numbers for reports.
    """

    first_row: int
    last_row: int
    first_col: int
    last_col: int
    valid: bool = True
    reason: str = ""
    warning: str = ""
    mode: str = "angle"

    @property
    def one_based(self) -> tuple[int, int, int, int]:
        """(first_row, last_row, first_col, last_col), 1-based as NRSH prints them."""
        return (self.first_row + 1, self.last_row + 1, self.first_col + 1, self.last_col + 1)

    @property
    def rows(self) -> int:
        """Number of rows."""
        return self.last_row - self.first_row + 1

    @property
    def cols(self) -> int:
        """Number of columns."""
        return self.last_col - self.first_col + 1

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.rows, self.cols

    @property
    def slices(self) -> tuple[slice, slice]:
        """``(row_slice, col_slice)`` selecting the window (only meaningful when valid)."""
        return slice(self.first_row, self.last_row + 1), slice(self.first_col, self.last_col + 1)

    def as_list(self) -> list[int]:
        """``[first_row, last_row, first_col, last_col]`` (0-based), as in views.json.

        Returns
        -------
        list of int
            The four indices.
        """
        return [self.first_row, self.last_row, self.first_col, self.last_col]


def tand(angle_deg: float) -> float:
    """tan of an angle in degrees, exact at multiples of 45° (like MATLAB's ``tand``).

    Parameters
    ----------
    angle_deg : float
        The angle, degrees.

    Returns
    -------
    float
        Its tangent.
    """
    a = float(angle_deg)
    r = math.fmod(a, 180.0)
    if r == 0.0:
        return 0.0
    if abs(r) == 45.0 or abs(r) == 135.0:
        return math.copysign(1.0, r) * (1.0 if abs(r) == 45.0 else -1.0)
    return math.tan(math.radians(a))


def round_half_away(x: float) -> int:
    """MATLAB ``round``: half away from zero (numpy rounds half to even).

    Parameters
    ----------
    x : float
        The number.

    Returns
    -------
    int
        Rounded half away from zero.
    """
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def is_pixel_aperture(aperture) -> bool:
    """True when ``aperture`` is NRSH's pixel-mode ``[h_px, w_px]``.

    Parameters
    ----------
    aperture : float or sequence
        An aperture.

    Returns
    -------
    bool
        A (h_px, w_px) pair.
    """
    return (
        isinstance(aperture, Sequence | np.ndarray)
        and not isinstance(aperture, str)
        and len(aperture) == 2
    )


def _finish(fr: int, lr: int, fc: int, lc: int, h: int, w: int, mode: str) -> Window:
    """Apply NRSH's clamps, square fix and out-of-bounds check to 1-based indices."""
    if fr == 0:
        fr = 1
    if lr == h + 1:
        lr = h
    if fc == 0:
        fc = 1
    if lc == w + 1:
        lc = w
    nr, nc = lr - fr + 1, lc - fc + 1
    warning = ""
    if nr == nc + 1:
        lc -= 1  # NRSH drops the last column (it widens the mismatch; kept for parity)
    elif nc == nr + 1:
        lr -= 1
    elif nr != nc:
        warning = f"aperture is {nr} x {nc} samples, not square"
    problems = []
    if not (1 <= fr <= h and 1 <= lr <= h):
        problems.append(f"rows {fr}..{lr} outside 1..{h}")
    if not (1 <= fc <= w and 1 <= lc <= w):
        problems.append(f"columns {fc}..{lc} outside 1..{w}")
    if lr < fr or lc < fc:
        problems.append("empty window")
    return Window(
        fr - 1,
        lr - 1,
        fc - 1,
        lc - 1,
        valid=not problems,
        reason="; ".join(problems),
        warning=warning,
        mode=mode,
    )


def aperture_window(
    shape: tuple[int, int],
    pitch: tuple[float, float] | float,
    *,
    distance_m: float,
    h_angle_deg: float,
    v_angle_deg: float,
    aperture_deg,
) -> Window | None:
    """NRSH's synthetic-aperture window for one view.

    Parameters
    ----------
    shape : (H, W)
        Array the window indexes (the hologram, or for NRSH's orthographic mode the
        spectrum array of the same size).
    pitch : (px, py) or float
        Sampling pitch in metres.
    distance_m : float
        Reconstruction distance z (its absolute value is used).
    h_angle_deg, v_angle_deg : float
        Angle mode: view angles in degrees (h positive right, v positive up). Pixel mode:
        the window position in [−1, 1].
    aperture_deg : float or (int, int)
        Aperture half-angle in degrees (0: no aperture, returns ``None``), or NRSH's
        pixel mode ``[h_px, w_px]``.

    Returns
    -------
    Window or None
        The window with ``valid`` set by NRSH's out-of-bounds rule; ``None`` when there is
        no aperture (the whole hologram is used).

    Examples
    --------
    >>> w = aperture_window((64, 64), 1e-6, distance_m=1e-4, h_angle_deg=0,
    ...                     v_angle_deg=0, aperture_deg=10)
    >>> w.as_list(), w.valid
    ([13, 49, 13, 49], True)
    """
    h, w = int(shape[0]), int(shape[1])
    px, py = (float(pitch), float(pitch)) if np.isscalar(pitch) else map(float, pitch)
    if is_pixel_aperture(aperture_deg):
        return pixel_window(
            (h, w), h_pos=h_angle_deg, v_pos=v_angle_deg, size_px=tuple(aperture_deg)
        )
    a = float(aperture_deg)
    if a == 0:
        return None
    a = check("aperture_deg", a)
    z = abs(float(distance_m))
    ta, th, tv = tand(a), tand(h_angle_deg), tand(v_angle_deg)
    x_lo, x_hi = z * (th - ta), z * (th + ta)
    y_lo, y_hi = z * (tv - ta), z * (tv + ta)
    fr = math.trunc(h / 2 - math.ceil(y_hi / py))
    lr = math.trunc(h / 2 - math.floor(y_lo / py))
    fc = math.trunc(math.floor(x_lo / px) + w / 2)
    lc = math.trunc(math.ceil(x_hi / px) + w / 2)
    return _finish(fr, lr, fc, lc, h, w, "angle")


def pixel_window(
    shape: tuple[int, int], *, h_pos: float, v_pos: float, size_px: tuple[int, int]
) -> Window:
    """NRSH's pixel-mode window: ``size_px = (h_px, w_px)`` sliding with h, v in [−1, 1].

    Centre row H/2 − (H/2 − h_px/2)·v, centre column W/2 + (W/2 − w_px/2)·h (v positive
    up, h positive right), rounded half away from zero as MATLAB does; the window starts
    ``h_px/2`` before its centre.

    Parameters
    ----------
    shape : (int, int)
        Hologram (rows, cols).
    h_pos : float
        Horizontal position in [−1, 1].
    v_pos : float
        Vertical position in [−1, 1].
    size_px : (int, int)
        (h_px, w_px) window size.

    Returns
    -------
    Window
        The window (``valid`` False with a reason when it does not fit).
    """
    h, w = int(shape[0]), int(shape[1])
    hp, wp = (int(s) for s in size_px)
    if hp <= 0 or wp <= 0:
        raise ParameterError(
            f"pixel aperture must be positive, got {size_px}", field="aperture_deg"
        )
    for name, val in (("h_angle_deg", h_pos), ("v_angle_deg", v_pos)):
        if not FIELDS["h_pos"].in_bounds(val):
            raise ParameterError(
                f"pixel-mode position must be within [-1, 1], got {val}", field=name
            )
    cr = h / 2 - (h / 2 - hp / 2) * v_pos
    cc = w / 2 + (w / 2 - wp / 2) * h_pos
    fr = round_half_away(cr - hp / 2) + 1
    fc = round_half_away(cc - wp / 2) + 1
    return _finish(fr, fr + hp - 1, fc, fc + wp - 1, h, w, "pixel")


def hann2d(rows: int, cols: int, *, dtype=np.float32) -> np.ndarray:
    """Outer product of two symmetric Hann windows, w(n) = 0.5(1 − cos(2πn/(N−1))).

    ``numpy.hanning`` (a length-1 window is [1]). Shape (rows, cols).

    Parameters
    ----------
    rows : int
        Window rows.
    cols : int
        Window cols.
    dtype : numpy dtype
        Of the result.

    Returns
    -------
    ndarray (rows, cols)
        The weights.
    """
    return np.outer(np.hanning(int(rows)), np.hanning(int(cols))).astype(dtype)


def apply_window(field: np.ndarray, window: Window | None, *, apod: bool) -> np.ndarray:
    """The field zeroed outside ``window`` (Hann-weighted inside with ``apod``), same size.

    ``field`` is (H, W) or (H, W, C); a new array is returned (the input is not changed).

    Parameters
    ----------
    field : complex64 ndarray (H, W)
        One colour's field.
    window : Window or None
        The window (None: the field unchanged).
    apod : bool
        Hann weighting (NRSH's apod).

    Returns
    -------
    complex64 ndarray (H, W)
        The windowed field.
    """
    if window is None:
        return field.copy()
    out = np.zeros_like(field)
    rs, cs = window.slices
    sub = field[rs, cs]
    if apod:
        win = hann2d(window.rows, window.cols)
        if field.ndim == 3:
            win = win[:, :, None]
        out[rs, cs] = sub * win
    else:
        out[rs, cs] = sub
    return out


def max_valid_angle_deg(
    shape: tuple[int, int],
    pitch: tuple[float, float] | float,
    *,
    distance_m: float,
    aperture_deg: float,
    v_angle_deg: float = 0.0,
    axis: str = "h",
    symmetric: bool = True,
) -> float | None:
    """The largest angle (degrees, ≥ 0) whose aperture still fits, by NRSH's rule.

    Searches along ``axis``; the result is rounded down to 0.01° and verified valid.

    Parameters
    ----------
    shape : (int, int)
        Hologram (rows, cols).
    pitch : (float, float) or float
        Pixel pitch, metres.
    distance_m : float
        Reconstruction distance z, metres.
    aperture_deg : float
        ψ, degrees.
    v_angle_deg : float
        φ, vertical view angle, degrees.
    axis : str
        "h": horizontal angle at vertical angle ``v_angle_deg``; "v": vertical angle at
        horizontal angle 0.
    symmetric : bool
        Both +θ and −θ must fit.

    Returns
    -------
    float or None
        The angle; None when even θ = 0 does not fit.
    """
    if float(aperture_deg) == 0:
        return 89.0

    def ok(t: float) -> bool:
        for s in (1, -1) if symmetric else (1,):
            if axis == "h":
                win = aperture_window(
                    shape,
                    pitch,
                    distance_m=distance_m,
                    h_angle_deg=s * t,
                    v_angle_deg=v_angle_deg,
                    aperture_deg=aperture_deg,
                )
            else:
                win = aperture_window(
                    shape,
                    pitch,
                    distance_m=distance_m,
                    h_angle_deg=0.0,
                    v_angle_deg=s * t,
                    aperture_deg=aperture_deg,
                )
            if win is not None and not win.valid:
                return False
        return True

    if not ok(0.0):
        return None
    lo, hi = 0.0, 89.0
    if ok(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    t = math.floor(lo * 100) / 100
    while t > 0 and not ok(t):
        t = round(t - 0.01, 2)
    return max(t, 0.0)


# -- physical orthographic view: a band of spatial frequencies ---------------------------


def band_limits(
    *, wavelength_m: float, h_angle_deg: float, v_angle_deg: float, aperture_deg: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Band of the physical orthographic view, ((fx_lo, fx_hi), (fy_lo, fy_hi)) in 1/m.

    Centred on fx = sin θ/λ, fy = sin φ/λ (fy along y, positive up), half-width sin ψ/λ.
    The sign is chosen so that a deeper point moves the same way as under the perspective
    aperture for the same θ (docs/nrsh_port.md, "View models").

    Parameters
    ----------
    wavelength_m : float
        λ, metres.
    h_angle_deg : float
        θ, horizontal view angle, degrees.
    v_angle_deg : float
        φ, vertical view angle, degrees.
    aperture_deg : float
        ψ, degrees.

    Returns
    -------
    ((float, float), (float, float))
        The fx and fy limits, 1/m.
    """
    s = math.sin(math.radians(aperture_deg)) / wavelength_m
    fx = math.sin(math.radians(h_angle_deg)) / wavelength_m
    fy = math.sin(math.radians(v_angle_deg)) / wavelength_m
    return (fx - s, fx + s), (fy - s, fy + s)


def band_bins(freqs: np.ndarray, lo: float, hi: float, *, apod: bool):
    """FFT-order bins of ``freqs`` within [lo, hi], sorted by frequency, and their weights
    (float32): the band of a physical orthographic view, Hann-weighted with ``apod``,
    w = ½(1 + cos(π (f − centre)/half)), else 1.

    Parameters
    ----------
    freqs : float ndarray
        FFT-order frequencies, 1/m.
    lo : float
        Lower band edge, 1/m.
    hi : float
        Upper band edge, 1/m.
    apod : bool
        Hann weighting (NRSH's apod).

    Returns
    -------
    (int ndarray, float32 ndarray)
        Bins and weights.
    """
    idx = np.nonzero((freqs >= lo) & (freqs <= hi))[0]
    idx = idx[np.argsort(freqs[idx], kind="stable")]
    if apod:
        centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        wgt = 0.5 * (1 + np.cos(np.pi * (freqs[idx].astype(np.float64) - centre) / half))
    else:
        wgt = np.ones(idx.size)
    return idx, wgt.astype(np.float32)


def orthographic_reason(
    pitch: tuple[float, float],
    wavelengths_m: Sequence[float],
    *,
    h_angle_deg: float,
    v_angle_deg: float,
    aperture_deg: float,
) -> str:
    """Empty when the band fits inside ±1/(2p) for every wavelength, else why not.

    Parameters
    ----------
    pitch : (float, float)
        Pixel pitch, metres.
    wavelengths_m : sequence of float
        One wavelength per colour, metres.
    h_angle_deg : float
        θ, horizontal view angle, degrees.
    v_angle_deg : float
        φ, vertical view angle, degrees.
    aperture_deg : float
        ψ, degrees.

    Returns
    -------
    str
        The reason, or empty.
    """
    px, py = pitch
    for lam in wavelengths_m:
        (x0, x1), (y0, y1) = band_limits(
            wavelength_m=lam,
            h_angle_deg=h_angle_deg,
            v_angle_deg=v_angle_deg,
            aperture_deg=aperture_deg,
        )
        nx, ny = 1 / (2 * px), 1 / (2 * py)
        if x0 < -nx or x1 > nx or y0 < -ny or y1 > ny:
            return (
                f"direction band exceeds the sampled spectrum (±{nx:.4g} 1/m) at {lam * 1e9:g} nm"
            )
    return ""


def max_orthographic_angle_deg(
    pitch: tuple[float, float],
    wavelengths_m: Sequence[float],
    *,
    aperture_deg: float,
    v_angle_deg: float = 0.0,
    axis: str = "h",
) -> float | None:
    """Largest θ (degrees) whose band fits for every wavelength (``None``: none fits).

    Parameters
    ----------
    pitch : (float, float)
        Pixel pitch, metres.
    wavelengths_m : sequence of float
        One wavelength per colour, metres.
    aperture_deg : float
        ψ, degrees.
    v_angle_deg : float
        φ, vertical view angle, degrees.
    axis : str
        "h" or "v".

    Returns
    -------
    float or None
        The angle.
    """
    p = pitch[0] if axis == "h" else pitch[1]
    lam = min(wavelengths_m)
    lim = lam / (2 * p) - math.sin(math.radians(aperture_deg))
    other = v_angle_deg if axis == "h" else 0.0
    if orthographic_reason(
        pitch,
        wavelengths_m,
        h_angle_deg=0 if axis == "h" else other,
        v_angle_deg=other if axis == "h" else 0,
        aperture_deg=aperture_deg,
    ):
        return None
    if lim >= 1:
        return 89.0
    return math.floor(math.degrees(math.asin(lim)) * 100) / 100
