"""Index and resampling helpers shared by the fast engine's two view models.

Periodic index runs (:func:`mod_pieces`, :func:`index_span`, :func:`take_mod`), linear
interpolation weights and matrices, the raised-cosine band taper, and
:func:`bin_to_grid`, the area average used for "the same picture" comparisons
(docs/fast_engine.md).
"""

from __future__ import annotations

import math

import numpy as np


def round_up(n: int, step: int) -> int:
    """``n`` rounded up to a multiple of ``step``.

    Parameters
    ----------
    n : int
        The number.
    step : int
        The multiple.

    Returns
    -------
    int
        The multiple of step ≥ n.
    """
    return int(-(-int(n) // step) * step)


def sin_of_tan(t: float) -> float:
    """sin α for tan α = ``t``.

    Parameters
    ----------
    t : float
        Tan α.

    Returns
    -------
    float
        Sin α.
    """
    return t / math.sqrt(1 + t * t)


def soft_band(s: np.ndarray, lo: float, hi: float, taper_lo: float, taper_hi: float) -> np.ndarray:
    """float32 weights: 1 inside [lo, hi], a raised cosine to 0 over ``taper_lo`` below
    and ``taper_hi`` above (same units as ``s``).

    Parameters
    ----------
    s : ndarray
        Positions.
    lo : float
        Lower edge of the flat part.
    hi : float
        Upper edge of the flat part.
    taper_lo : float
        Taper width below lo.
    taper_hi : float
        Taper width above hi.

    Returns
    -------
    float32 ndarray
        Weights in [0, 1], shaped like s.
    """
    t = np.zeros(s.shape)
    below, above = s < lo, s > hi
    t[below] = (lo - s[below]) / taper_lo if taper_lo > 0 else 1.0
    t[above] = (s[above] - hi) / taper_hi if taper_hi > 0 else 1.0
    t = np.clip(t, 0.0, 1.0)
    return (0.5 + 0.5 * np.cos(np.pi * t)).astype(np.float32)


def lin_weights(pos: np.ndarray, n: int):
    """Linear-interpolation indices (mod ``n``) and float32 weights for real ``pos``.

    Parameters
    ----------
    pos : ndarray
        Fractional positions.
    n : int
        Period of the indices.

    Returns
    -------
    (k0, k1, w)
        Sample ``pos[i]`` = (1 − w[i])·a[k0[i]] + w[i]·a[k1[i]].
    """
    k0 = np.floor(pos)
    w = (pos - k0).astype(np.float32)
    k0 = k0.astype(np.int64) % n
    return k0, (k0 + 1) % n, w


def interp_matrix(
    k0: np.ndarray,
    k1: np.ndarray,
    w: np.ndarray,
    n_in: int,
    *,
    transpose: bool = False,
    scale: float = 1.0,
):
    """Sparse (len(k0), n_in) float32 CSR matrix of linear interpolation: row i holds
    scale·(1 − w[i]) at k0[i] and scale·w[i] at k1[i] (``transpose``: its transpose,
    built as CSR, for ``dense @ matrix``).

    Parameters
    ----------
    k0 : int ndarray
        Left neighbour of each output.
    k1 : int ndarray
        Right neighbour.
    w : float32 ndarray
        Weight of k1.
    n_in : int
        Input length.
    transpose : bool
        Build the transpose.
    scale : float
        Factor of every entry.

    Returns
    -------
    scipy.sparse.csr_matrix
        (len(k0), n_in), or its transpose.
    """
    import scipy.sparse as sp

    n = k0.size
    vals = np.empty((n, 2), dtype=np.float32)
    vals[:, 0] = 1 - w
    vals[:, 1] = w
    if scale != 1.0:
        vals *= np.float32(scale)
    if transpose:
        rows = np.concatenate([np.arange(n), np.arange(n)])
        cols = np.concatenate([k0, k1])
        return sp.csr_matrix((vals.T.ravel(), (cols, rows)), shape=(n_in, n))
    # two entries a row, built directly (no COO sort)
    idx = np.stack([k0, k1], axis=1).astype(np.int32).ravel()
    ptr = np.arange(0, 2 * n + 1, 2, dtype=np.int32)
    return sp.csr_matrix((vals.ravel(), idx, ptr), shape=(n, n_in))


def mod_pieces(start: int, count: int, n: int) -> list[tuple[int, int, int, int]]:
    """``count`` consecutive indices from signed ``start`` (mod ``n``) as at most two
    (src_lo, src_hi, dst_lo, dst_hi) slices: src in the mod-n array, dst in 0…count.

    Parameters
    ----------
    start : int
        Signed first index.
    count : int
        Number of indices.
    n : int
        The period.

    Returns
    -------
    list of (int, int, int, int)
        (src_lo, src_hi, dst_lo, dst_hi) slices.
    """
    s0 = start % n
    if s0 + count <= n:
        return [(s0, s0 + count, 0, count)]
    first = n - s0
    return [(s0, n, 0, first), (0, count - first, first, count)]


def index_span(k0: np.ndarray, k1: np.ndarray, n: int) -> tuple[int, int]:
    """(start, count): the shortest run of consecutive indices mod ``n`` holding every
    entry of ``k0`` and ``k1`` (the bins a linear interpolation reads).

    Parameters
    ----------
    k0 : int ndarray
        Indices.
    k1 : int ndarray
        Indices.
    n : int
        The period.

    Returns
    -------
    (int, int)
        (start, count).
    """
    used = np.zeros(n, dtype=bool)
    used[k0] = True
    used[k1] = True
    idx = np.nonzero(used)[0]
    if idx.size == n:
        return 0, n
    gaps = np.diff(np.concatenate([idx, [idx[0] + n]]))
    g = int(np.argmax(gaps))  # the largest gap of unused bins is left out
    start = int(idx[(g + 1) % idx.size])
    return start, int(n - gaps[g] + 1)


def take_mod(a: np.ndarray, start: int, count: int, axis: int, *, view: bool = False) -> np.ndarray:
    """``count`` consecutive entries from signed index ``start`` (mod size) along
    ``axis``: a new array, or with ``view`` a view of ``a`` when it does not wrap.

    Parameters
    ----------
    a : ndarray
        The array.
    start : int
        Signed first index.
    count : int
        Entries taken.
    axis : int or str
        The axis.
    view : bool
        A view when it does not wrap.

    Returns
    -------
    ndarray
        The entries.
    """
    n = a.shape[axis]
    s0 = start % n
    if s0 + count <= n:
        sl = [slice(None)] * a.ndim
        sl[axis] = slice(s0, s0 + count)
        return a[tuple(sl)] if view else np.array(a[tuple(sl)], copy=True)
    first = n - s0
    sl1 = [slice(None)] * a.ndim
    sl2 = [slice(None)] * a.ndim
    sl1[axis] = slice(s0, n)
    sl2[axis] = slice(0, count - first)
    return np.concatenate([a[tuple(sl1)], a[tuple(sl2)]], axis=axis)


def bin_to_grid(a: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Area-average a 2-D (or (H, W, C)) array onto ``shape`` cells covering the same area.

    Exact fractional-overlap weights (each output cell is the mean of the input over its
    area), so sizes need not divide.

    Parameters
    ----------
    a : ndarray (H, W) or (H, W, C)
    shape : (rows, cols)

    Returns
    -------
    float64 ndarray (rows, cols[, C])
    """
    a = np.asarray(a, dtype=np.float64)
    ay = _area_matrix(a.shape[0], shape[0])
    ax = _area_matrix(a.shape[1], shape[1])
    if a.ndim == 2:
        return ay @ a @ ax.T
    return np.einsum("ij,jkc,lk->ilc", ay, a, ax)


def _area_matrix(n_in: int, n_out: int) -> np.ndarray:
    edges_in = np.arange(n_in + 1) / n_in
    edges_out = np.arange(n_out + 1) / n_out
    lo = np.maximum(edges_out[:-1, None], edges_in[None, :-1])
    hi = np.minimum(edges_out[1:, None], edges_in[None, 1:])
    m = np.clip(hi - lo, 0, None)
    return m / m.sum(axis=1, keepdims=True)
