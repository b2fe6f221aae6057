"""NRSH 13's DC filter of WUT display holograms (docs/nrsh_port.md part 2 §4, step 2a).

A real mask multiplies the complex field just after propagation, the same mask for every
colour channel. ``wut`` (the default) is a notch with linear ramps; any other name is a
window function w of that name, the kernel being 1 − outer(w(fr), w(fc)) padded with ones.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from hol2lfd_qt.errors import ParameterError


def mround(x: float) -> int:
    """MATLAB's ``round``: half away from zero.

    Parameters
    ----------
    x : float

    Returns
    -------
    int
    """
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def _sym(n: int) -> tuple[np.ndarray, int]:
    return np.arange(n, dtype=np.float64), n - 1


def _tukey(n: int, r: float = 0.5) -> np.ndarray:
    x = np.linspace(0.0, 1.0, n)
    w = np.ones(n)
    lo = x < r / 2
    hi = x >= 1 - r / 2
    w[lo] = 0.5 * (1 + np.cos(2 * np.pi / r * (x[lo] - r / 2)))
    w[hi] = 0.5 * (1 + np.cos(2 * np.pi / r * (x[hi] - 1 + r / 2)))
    return w


def window(name: str, n: int) -> np.ndarray:
    """The symmetric window ``name`` of length n, as Octave's signal package computes it.

    Parameters
    ----------
    name : str
        ``hann``, ``hanning`` (Octave's, = hann), ``hamming``, ``blackman``, ``bartlett``,
        ``triang``, ``gausswin``, ``tukeywin`` (r = ½), ``kaiser`` (β = ½) or ``rectwin``
        (case-insensitive).
    n : int
        Length (≥ 1; length 1 gives [1]).

    Returns
    -------
    float64 ndarray (n,)

    Raises
    ------
    ParameterError
        An unknown window name (NRSH fails when it calls it).
    """
    t = name.lower()
    if t not in WINDOWS:
        raise ParameterError(
            f"DC filter window '{name}' is not known (NRSH: feval: function '{name}' not found); "
            f"expected wut or one of {', '.join(WINDOWS)}",
            field="dc_filter_type",
        )
    if n == 1:
        return np.ones(1)
    k, m = _sym(n)
    if t in ("hann", "hanning"):
        return 0.5 - 0.5 * np.cos(2 * np.pi * k / m)
    if t == "hamming":
        return 0.54 - 0.46 * np.cos(2 * np.pi * k / m)
    if t == "blackman":
        return 0.42 - 0.5 * np.cos(2 * np.pi * k / m) + 0.08 * np.cos(4 * np.pi * k / m)
    if t == "bartlett":
        return 1 - np.abs(2 * k / m - 1)
    if t == "triang":
        return 1 - np.abs(2 * k - m) / (n + n % 2)
    if t == "gausswin":
        return np.exp(-0.5 * (2.5 * (2 * k - m) / m) ** 2)
    if t == "tukeywin":
        return _tukey(n)
    if t == "kaiser":
        beta = 0.5
        return np.i0(2 * beta * np.sqrt(k * (m - k)) / m) / np.i0(beta)
    return np.ones(n)  # rectwin


WINDOWS = (
    "hann",
    "hanning",
    "hamming",
    "blackman",
    "bartlett",
    "triang",
    "gausswin",
    "tukeywin",
    "kaiser",
    "rectwin",
)


def filter_size(q: float) -> float:
    """The size NRSH uses: q < 0 is refused, q > 1 warns and becomes 0.5.

    Parameters
    ----------
    q : float
        ``dc_filter_size``.

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        q < 0.
    """
    if not math.isfinite(q) or q < 0:
        raise ParameterError(
            f"dc_filter_size must be a non-negative number, got {q}", field="dc_filter_size"
        )
    if q > 1:
        warnings.warn(
            "Warning in nrsh: the DC filter size is out of the allowed range [0, 1]. "
            "The default value of 0.50 is used.",
            UserWarning,
            stacklevel=2,
        )
        return 0.5
    return q


def _ramp(f: int, w: int) -> np.ndarray:
    if w == 0:
        return np.ones(f)
    rise = np.arange(1, w + 1, dtype=np.float64) / w
    return np.concatenate([rise, np.ones(f - 2 * w), rise[::-1]])


def wut_mask(shape: tuple[int, int], q: float) -> np.ndarray:
    """The ``wut`` notch: ones, with 1 − outer(ramp_y, ramp_x) over the centre window.

    fx = 2·mround(q·C/2), fy = 2·mround(q·R/2), ramps of wx = mround(0.7·fx/2) (wy) samples;
    the window is rows R/2 − fy/2 … R/2 + fy/2 − 1 (columns likewise).

    Parameters
    ----------
    shape : (int, int)
        (R, C); both even whenever the filter is not empty.
    q : float
        Filter size in [0, 1].

    Returns
    -------
    float64 ndarray (R, C)

    Raises
    ------
    ParameterError
        R or C odd with a non-empty filter (MATLAB's index error).
    """
    r, c = shape
    fx, fy = 2 * mround(q * c / 2), 2 * mround(q * r / 2)
    m = np.ones((r, c))
    if fx == 0 or fy == 0:
        return m
    if r % 2 or c % 2:
        raise ParameterError(
            f"the wut DC filter needs an even-sized field, got {r}x{c} (NRSH: index error)",
            field="dc_filter_size",
        )
    wx, wy = mround(0.7 * fx / 2), mround(0.7 * fy / 2)
    m[r // 2 - fy // 2 : r // 2 + fy // 2, c // 2 - fx // 2 : c // 2 + fx // 2] = 1 - np.outer(
        _ramp(fy, wy), _ramp(fx, wx)
    )
    return m


def window_mask(shape: tuple[int, int], q: float, name: str) -> np.ndarray:
    """The window DC filter: 1 − outer(w(fr), w(fc)) padded with ones to (R, C).

    fr = mround(R·q), fc = mround(C·q), each reduced by 1 if odd; the pad is
    mround((R − fr)/2) rows (columns likewise) on both sides. A zero size gives ones (MATLAB's
    empty window).

    Parameters
    ----------
    shape : (int, int)
        (R, C).
    q : float
        Filter size in [0, 1].
    name : str
        Window name (:func:`window`).

    Returns
    -------
    float64 ndarray (R, C)

    Raises
    ------
    ParameterError
        An unknown window, or a padded size that is not (R, C) (NRSH: "product:
        nonconformant arguments").
    """
    r, c = shape
    fr, fc = mround(r * q), mround(c * q)
    fr -= fr % 2
    fc -= fc % 2
    window(name, 1)  # an unknown name fails first
    if fr == 0 or fc == 0:
        return np.ones((r, c))
    k = 1 - np.outer(window(name, fr), window(name, fc))
    pr, pc = mround((r - fr) / 2), mround((c - fc) / 2)
    if fr + 2 * pr != r or fc + 2 * pc != c:
        raise ParameterError(
            f"the {name} DC filter needs an even-sized field, got {r}x{c} "
            "(NRSH: product: nonconformant arguments)",
            field="dc_filter_type",
        )
    return np.pad(k, ((pr, pr), (pc, pc)), constant_values=1.0)


def dc_mask(shape: tuple[int, int], kind: str, q: float) -> np.ndarray:
    """The DC filter mask NRSH multiplies the propagated field by.

    Parameters
    ----------
    shape : (int, int)
        (R, C) of the field.
    kind : str
        ``dc_filter_type`` (``wut`` or a window name; case-insensitive).
    q : float
        ``dc_filter_size`` (checked by :func:`filter_size`).

    Returns
    -------
    float64 ndarray (R, C)
    """
    q = filter_size(float(q))
    if kind.lower() == "wut":
        return wut_mask(shape, q)
    return window_mask(shape, q, kind)


def apply_dc_filter(u: np.ndarray, kind: str, q: float) -> np.ndarray:
    """``u`` (R, C) or (R, C, ch) times the DC mask (every channel alike), u's dtype.

    Parameters
    ----------
    u : complex ndarray
    kind : str
    q : float

    Returns
    -------
    complex ndarray
    """
    m = dc_mask(u.shape[:2], kind, q)
    if u.ndim == 3:
        m = m[:, :, None]
    return (u * m).astype(u.dtype, copy=False)
