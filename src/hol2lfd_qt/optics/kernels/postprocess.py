"""NRSH post-processing: amplitude, percentile clip (Hazen), stretch, quantisation.

docs/nrsh_port.md, "What is reproduced", steps 3–5. Clip levels are computed jointly over all colour channels; the
levels of the first view of a run are reused for all later views (:mod:`sweep`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.png import write_png as _w


def amplitude(u: np.ndarray, *, intensity: bool = False) -> np.ndarray:
    """|U| (or |U|² with ``intensity``) as float32.

    Parameters
    ----------
    u : complex ndarray
        The field.
    intensity : bool
        |U|² instead of |U|.

    Returns
    -------
    float32 ndarray
        |U| or |U|², u's shape.
    """
    a = np.abs(u).astype(np.float32, copy=False)
    if intensity:
        np.multiply(a, a, out=a)
    return a


def _absolute_levels(config: NRSHConfig) -> tuple[float, float] | None:
    lo = config.extra.get("clip_min")
    hi = config.extra.get("clip_max")
    if lo is None or hi is None:
        return None
    lo = float(lo[0] if isinstance(lo, tuple) else lo)
    hi = float(hi[0] if isinstance(hi, tuple) else hi)
    return (lo, hi) if lo > -1 and hi > -1 else None


def clip_levels(amplitude: np.ndarray, config: NRSHConfig) -> tuple[float, float]:
    """The (min, max) stretch levels NRSH derives from one reconstruction.

    Absolute levels from the config (``clip_min``/``clip_max``, both > −1) win. Otherwise,
    with ``perc_clip``, the maximum is the ``perc_value``-th percentile of all values
    (Hazen definition) and the minimum is the minimum of the clipped array; without it,
    the array's min and max.

    Parameters
    ----------
    amplitude : float32 ndarray (H, W, C)
        The view before clipping.
    config : NRSHConfig
        The reconstruction settings.

    Examples
    --------
    >>> from hol2lfd_qt.io.nrsh_config import NRSHConfig
    >>> cfg = NRSHConfig(wlen=(5e-7,), pixel_pitch=(1e-6,), perc_clip=True, perc_value=50)
    >>> clip_levels(np.array([1.0, 2.0, 3.0, 10.0]), cfg)
    (1.0, 2.5)

    Returns
    -------
    (float, float)
        (low, high) levels.
    """
    absolute = _absolute_levels(config)
    if absolute is not None:
        return absolute
    a = np.asarray(amplitude)
    if config.perc_clip:
        hi = float(np.percentile(a, config.perc_value, method="hazen"))
        lo = float(min(a.min(), hi))
        return lo, hi
    return float(a.min()), float(a.max())


def apply_clip(
    amplitude: np.ndarray, levels: tuple[float, float], config: NRSHConfig
) -> np.ndarray:
    """Clamp to ``levels`` and map to [0, 1]; float32, a new array.

    With ``hist_stretch``: (x − lo)/(hi − lo), NRSH's stretch. Without it NRSH leaves the
    clamped values as they are; this port then divides by ``hi`` so that the image is in
    [0, 1] for the quilt path. The NRSH-faithful PNG is unaffected, because the final
    quantisation renormalises every image by its own min and max anyway.

    Parameters
    ----------
    amplitude : float32 ndarray (H, W, C)
        The view before clipping.
    levels : (float, float)
        (low, high) from clip_levels.
    config : NRSHConfig
        The reconstruction settings.

    Returns
    -------
    float32 ndarray (H, W, C)
        In [0, 1].
    """
    lo, hi = float(levels[0]), float(levels[1])
    x = np.clip(np.asarray(amplitude, dtype=np.float32), np.float32(lo), np.float32(hi))
    if config.hist_stretch:
        span = hi - lo
        x -= np.float32(lo)
        if span > 0:
            x /= np.float32(span)
        else:
            x[...] = 0
    elif hi > 0:
        x /= np.float32(hi)
    return x


#: Elements quantised per block by :func:`quantise` (a block stays in the CPU cache
#: through its five passes; the result does not depend on it).
QUANTISE_BLOCK = 1 << 16


def quantise(image: np.ndarray, bits: int, out: np.ndarray | None = None) -> np.ndarray:
    """NRSH's quantisation: x − min, ÷ max, × (2^bits − 1), round half away from zero.

    Computed in float32 in NRSH's order; uint8 for 8 bits, uint16 for 16. A constant image
    gives zeros. The work runs over blocks of rows (:data:`QUANTISE_BLOCK` elements), each
    element by the same float32 operations as on the whole array, so the values do not
    depend on the blocks; the max of x − min is max − min (float32 subtraction is
    monotonic).

    Parameters
    ----------
    image : float ndarray
        The image.
    bits : int
        8 or 16.
    out : integer ndarray or None
        Receives the result (the shape of ``image``; any integer dtype holding
        2^bits − 1, e.g. big-endian ``>u2`` inside a PNG scanline buffer).

    Examples
    --------
    >>> quantise(np.array([0.0, 0.5, 1.0], np.float32), 8)
    array([  0, 128, 255], dtype=uint8)

    Returns
    -------
    uint8 or uint16 ndarray
        The quantised image (``out`` when given).
    """
    if bits not in (8, 16):
        raise ValueError(f"bit depth must be 8 or 16, got {bits}")
    if out is None:
        out = np.empty(np.shape(image), np.uint8 if bits == 8 else np.uint16)
    if out.shape != np.shape(image):
        raise ValueError(f"out has shape {out.shape}, the image {np.shape(image)}")
    if out.size == 0:
        return out
    src = np.asarray(image)
    lo = np.float32(np.min(src))
    m = np.float32(np.float32(np.max(src)) - lo)
    rows = src.reshape(src.shape[0], -1) if src.ndim > 1 else src.reshape(1, -1)
    dst = out.reshape(rows.shape)
    step = max(1, QUANTISE_BLOCK // rows.shape[1])
    buf = np.empty((min(step, rows.shape[0]), rows.shape[1]), np.float32)
    for r0 in range(0, rows.shape[0], step):
        x = buf[: min(step, rows.shape[0] - r0)]
        np.subtract(rows[r0 : r0 + step], lo, out=x, dtype=np.float32)
        if m > 0:
            x /= m
        else:
            x[...] = 0
        x *= np.float32(2**bits - 1)
        x += np.float32(0.5)
        np.floor(x, out=x)  # values are >= 0: half away from zero
        dst[r0 : r0 + step] = x
    return out


def write_png(path, array: np.ndarray, *, text: dict | None = None):
    """Write a uint8/uint16 gray or RGB image as PNG, atomically (see :mod:`hol2lfd_qt.io.png`).

    Parameters
    ----------
    path : str or Path
        The file.
    array : uint8 or uint16 ndarray (H, W[, 3])
        The image.
    text : dict or None
        TEXt chunks.

    Returns
    -------
    Path
        The file.
    """

    return _w(path, array, text=text)


class RunClipLevels:
    """NRSH's clip levels over a run's views (docs/nrsh_port.md part 2 §9).

    View k uses (clip_min[k], clip_max[k]) (a single value: every view) as absolute levels
    when both are > −1; otherwise the percentile path of :func:`clip_levels`. With
    ``use_first_frame_reference`` (NRSH's default) view 0's levels replace every entry
    after view 0. :attr:`clip_min` / :attr:`clip_max` are the lists NRSH returns.

    Parameters
    ----------
    clip_min, clip_max : float or sequence of float
    n_views : int
    use_first_frame_reference : bool

    Raises
    ------
    ParameterError
        A list longer than 1 but shorter than the views ("mismatch in parameter list
        lengths, wrt. clip_min.").
    """

    def __init__(self, clip_min, clip_max, n_views: int, *, use_first_frame_reference=True):
        lists = []
        for name, v in (("clip_min", clip_min), ("clip_max", clip_max)):
            vals = [float(x) for x in np.atleast_1d(np.asarray(v, dtype=np.float64))]
            if 1 < len(vals) < n_views:
                raise ParameterError(
                    f"Error in nrsh: mismatch in parameter list lengths, wrt. {name}.", field=name
                )
            lists.append(vals)
        self.clip_min, self.clip_max = lists
        self.first = bool(use_first_frame_reference)

    def _at(self, vals: list[float], k: int) -> float:
        return vals[0] if len(vals) == 1 else vals[k]

    def levels(self, k: int, image: np.ndarray, config: NRSHConfig) -> tuple[float, float]:
        """The levels of view ``k`` (records them; view 0's become everyone's with reuse).

        Parameters
        ----------
        k : int
            The view's position among the valid views.
        image : float ndarray
            The view at step 4 (amplitude, or intensity with ``save_intensity``).
        config : NRSHConfig

        Returns
        -------
        (float, float)
        """
        lo, hi = self._at(self.clip_min, k), self._at(self.clip_max, k)
        if not (lo > -1 and hi > -1):
            plain = replace(config, extra={**config.extra, "clip_min": -1.0, "clip_max": -1.0})
            lo, hi = clip_levels(image, plain)
        if k == 0 and self.first:
            n = max(len(self.clip_min), len(self.clip_max))
            self.clip_min, self.clip_max = [lo] * n, [hi] * n
        else:
            for vals, x in ((self.clip_min, lo), (self.clip_max, hi)):
                if len(vals) > 1:
                    vals[k] = x
        return lo, hi
