"""Virtual lens: what an eye at horizontal angle α sees on a native panel image.

A preview and test model, not the vendor's optics (docs/looking_glass.md, "Native image
and virtual lens"). The view ``k`` assigned to a subpixel by the lenticular mapping is seen
from the camera angle ``α_k = (k / (N − 1) − 0.5) · viewCone``, so an eye at ``α`` sees view
``k(α) = round((α / viewCone + 0.5) · (N − 1))``. For every panel pixel and colour channel
the simulated picture takes a subpixel *of the same colour* close by whose assigned view is
``k(α)``.

Where to look: the phase ``f`` of a subpixel advances by ``pitch′ / screenW`` per pixel to
the right and by ``−tilt · pitch′ / screenH`` per row down. One lenticule period holds only
``screenW / pitch′`` same-colour subpixels (about 6 on the Portrait), fewer than the 48
views, so a purely horizontal neighbourhood cannot contain every view. The search window is
therefore one lenticule period wide and as many rows tall as needed (along the slanted
lenticule) for its phase offsets to leave no gap wider than one view (``1 / N``); about ±4
rows on the Portrait. In that window the subpixel whose phase is closest to the centre of
view ``k(α)``'s phase bin is taken. Near the panel edges only the part of the window on the
panel is searched, so a few edge pixels may show a neighbouring view.

That search depends only on the calibration and the number of views, not on the quilt:
:func:`prepare_lens` does it once (:class:`LensModel`, lookup tables per colour channel and
cell class), after which each viewing angle is a lookup and a gather giving exactly the
picture :func:`virtual_lens_view_reference` computes from scratch.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.quilt.native import cell_map, cell_periods, coordinate_at, view_phase


def view_for_angle(alpha_deg: float, *, view_cone_deg: float, n_views: int) -> int:
    """``k(α) = round((α / viewCone + 0.5) · (N − 1))`` clamped to ``[0, N − 1]``.

    Parameters
    ----------
    alpha_deg : float
        Horizontal viewing angle (degrees).
    view_cone_deg : float
        The display's view cone (degrees).
    n_views : int
        Number of views N.

    Returns
    -------
    int
    """
    k = round((alpha_deg / view_cone_deg + 0.5) * (n_views - 1))
    return int(min(max(k, 0), n_views - 1))


def view_angle_deg(k: int, *, view_cone_deg: float, n_views: int) -> float:
    """Camera angle of view ``k``: ``(k / (N − 1) − 0.5) · viewCone`` (0 for N = 1).

    Parameters
    ----------
    k : int
        View index.
    view_cone_deg : float
        The display's view cone (degrees).
    n_views : int
        Number of views N.

    Returns
    -------
    float
        Degrees.
    """
    if n_views == 1:
        return 0.0
    return (k / (n_views - 1) - 0.5) * view_cone_deg


def class_shifts(calibration, channel: int, row: int, col: int, offsets: np.ndarray):
    """Phase change of view phase ``w`` (mod 1) from pixel (``row``, ``col``) to each
    offset ``(dy, dx)`` (array rows down, columns right) for one colour channel.

    Exact for every pixel of the same cell class (same row mod and column mod as
    :func:`hol2lfd_qt.quilt.native.cell_periods`), since the coordinate is affine in the
    pixel position apart from the per-cell offsets.

    Parameters
    ----------
    calibration : hol2lfd_qt.lgp.Calibration
        The display's calibration.
    channel : int
        0, 1, 2 for R, G, B.
    row, col : int
        Array row (from the top) and column of the reference pixel.
    offsets : numpy.ndarray
        int (M, 2) offsets ``(dy, dx)``.

    Returns
    -------
    numpy.ndarray
        float64 (M,) in [0, 1).
    """
    h = calibration.screen_h
    y0 = h - 1 - row
    here = coordinate_at(calibration, channel, col, y0)
    there = coordinate_at(calibration, channel, col + offsets[:, 1], y0 - offsets[:, 0])
    delta = (there - here) * calibration.pitch_prime
    if calibration.inv_view:
        delta = -delta
    return np.mod(delta, 1.0)


def search_window(calibration, n_views: int, *, max_rows: int = 64) -> np.ndarray:
    """Offsets ``(dy, dx)`` searched around each pixel (see the module docstring).

    Parameters
    ----------
    calibration : hol2lfd_qt.lgp.Calibration
        The display's calibration.
    n_views : int
        Number of views N.
    max_rows : int
        Largest ``|dy|`` tried.

    Returns
    -------
    numpy.ndarray
        int (M, 2). ``dx`` spans one lenticule period; ``dy`` grows until, for every
        colour channel and cell class, the offsets' phase changes leave no gap wider than
        ``1 / n_views`` (or ``max_rows`` is reached).
    """
    step_x = calibration.pitch_prime / calibration.screen_w
    hx = max(1, math.ceil(1.0 / abs(step_x) / 2))
    py, px = cell_periods(calibration)
    dxs = np.arange(-hx, hx + 1)
    for hy in range(0, max_rows + 1):
        dys = np.arange(-hy, hy + 1)
        dy, dx = np.meshgrid(dys, dxs, indexing="ij")
        offsets = np.stack([dy.ravel(), dx.ravel()], axis=1)
        worst = 0.0
        for ch in range(3):
            for r in range(py):
                for c in range(px):
                    phases = np.sort(class_shifts(calibration, ch, r, c, offsets))
                    gaps = np.diff(np.concatenate([phases, phases[:1] + 1.0]))
                    worst = max(worst, float(gaps.max()))
        if worst < 1.0 / n_views:
            break
    return offsets


def virtual_lens_view_reference(
    native: np.ndarray, calibration, n_views: int, alpha_deg: float
) -> np.ndarray:
    """The picture an eye at horizontal angle ``alpha_deg`` sees on ``native``, computed
    from scratch (the definition :class:`LensModel` reproduces; about 3 s at 2048²).

    Parameters
    ----------
    native : numpy.ndarray
        (screen_h, screen_w, 3) panel image from :func:`native_image`.
    calibration : hol2lfd_qt.lgp.Calibration
        Any model's (subpixel cells included).
    n_views : int
        Views in the quilt the native image was made from.
    alpha_deg : float
        Horizontal viewing angle in degrees (0 = straight on; ±viewCone/2 at the edges).

    Returns
    -------
    numpy.ndarray
        Same shape and dtype as ``native``: at ``alpha_deg = α_k`` tile k as the panel
        shows it (letterboxed, at panel resolution).

    Raises
    ------
    ParameterError
        For a native image of the wrong shape, ``n_views < 1`` or a non-finite angle.
    """
    native = _check_native(native, calibration)
    _check_views(n_views)
    _check_angle(alpha_deg)
    h = calibration.screen_h
    w = calibration.screen_w
    k = view_for_angle(alpha_deg, view_cone_deg=calibration.view_cone_deg, n_views=n_views)
    offsets = search_window(calibration, n_views)
    target = (k + 0.5) / n_views
    cells = cell_map(calibration)
    py, px = cell_periods(calibration)
    out = np.empty_like(native)
    for c in range(3):
        want = np.mod(target - view_phase(calibration, c, cells), 1.0)
        for r0 in range(min(py, h)):
            for c0 in range(min(px, w)):
                shift = class_shifts(calibration, c, r0, c0, offsets)
                _fill_class(out, native, want, c, (r0, py), (c0, px), shift, offsets)
    return out


def _check_native(native, calibration) -> np.ndarray:
    native = np.asarray(native)
    h, w = calibration.screen_h, calibration.screen_w
    if native.shape != (h, w, 3):
        raise ParameterError(
            f"native image has shape {native.shape}; the calibration expects ({h}, {w}, 3)",
            field="native",
        )
    return native


def _check_views(n_views) -> None:
    if n_views < 1:
        raise ParameterError(f"n_views must be positive, got {n_views}", field="n_views")


def _check_angle(alpha_deg) -> None:
    if not math.isfinite(alpha_deg):
        raise ParameterError("expected a finite angle", field="alpha_deg")


def _fill_class(out, native, want, channel, rows, cols, shift, offsets) -> None:
    """Fill one cell class (every ``py``-th row from ``r0``, every ``px``-th column from
    ``c0``) of one channel of ``out``; near the edges only the offsets that stay on the
    panel are candidates."""
    (r0, py), (c0, px) = rows, cols
    h, w = native.shape[:2]
    hy, hx = int(np.abs(offsets[:, 0]).max()), int(np.abs(offsets[:, 1]).max())
    row_idx, col_idx = np.arange(r0, h, py), np.arange(c0, w, px)
    sub_want = want[r0::py, c0::px]
    sub_out = out[r0::py, c0::px, channel]
    for a0, a1, dy_lo, dy_hi in _edge_groups(row_idx, h, hy):
        for b0, b1, dx_lo, dx_hi in _edge_groups(col_idx, w, hx):
            keep = (
                (offsets[:, 0] >= dy_lo)
                & (offsets[:, 0] <= dy_hi)
                & (offsets[:, 1] >= dx_lo)
                & (offsets[:, 1] <= dx_hi)
            )
            dy, dx = _nearest_phase(sub_want[a0:a1, b0:b1], shift[keep], offsets[keep])
            src_r = row_idx[a0:a1, None] + dy
            src_c = col_idx[None, b0:b1] + dx
            sub_out[a0:a1, b0:b1] = native[src_r, src_c, channel]


def _edge_groups(idx: np.ndarray, n: int, half: int) -> list[tuple[int, int, int, int]]:
    """Runs ``(start, stop, lo, hi)`` of positions in ``idx`` (indices into 0..n-1)
    sharing the offset range ``lo..hi`` (clipped to ``-half..half``) that keeps
    ``index + offset`` inside 0..n-1."""
    groups: list[tuple[int, int, int, int]] = []
    for j, i in enumerate(idx.tolist()):
        lo, hi = max(-half, -i), min(half, n - 1 - i)
        if groups and groups[-1][2:] == (lo, hi):
            groups[-1] = (groups[-1][0], j + 1, lo, hi)
        else:
            groups.append((j, j + 1, lo, hi))
    return groups


def _nearest_phase(
    want: np.ndarray, shift: np.ndarray, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """For each wanted phase shift, the offset ``(dy, dx)`` whose shift is circularly
    nearest."""
    table, table_offsets = _sorted_table(shift, offsets)
    pick = _pick(table, want)
    return table_offsets[pick, 0], table_offsets[pick, 1]


def _sorted_table(shift: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shifts sorted, with the last one (−1) before and the first one (+1) after (the
    circle unrolled), and their offsets."""
    order = np.argsort(shift)
    shift, offsets = shift[order], offsets[order]
    table = np.concatenate([shift[-1:] - 1.0, shift, shift[:1] + 1.0])
    table_offsets = np.concatenate([offsets[-1:], offsets, offsets[:1]])
    return table, table_offsets


def _pick(table: np.ndarray, want: np.ndarray) -> np.ndarray:
    """Index in ``table`` of the entry nearest each ``want`` (ties to the lower one)."""
    idx = np.clip(np.searchsorted(table, want), 1, len(table) - 1)
    return np.where(want - table[idx - 1] <= table[idx] - want, idx - 1, idx)


#: about this many phase bins in each lookup table of a prepared lens (rounded up to a
#: multiple of 2·N, so that every view's target phase falls on a bin edge)
LENS_BINS = 1 << 16
#: a bin is ambiguous when a decision boundary lies within this margin of it
_MARGIN = 1e-9
#: lookup-table entry of an ambiguous bin (computed exactly, per sample, at each step)
_AMBIGUOUS = np.iinfo(np.int32).min


class LensModel:
    """The virtual lens prepared once for a (calibration, number of views, sampling step);
    each look-around step is then a table lookup and a gather.

    ``view(native, α)`` equals ``virtual_lens_view_reference(native, …, α)[::step, ::step]``
    exactly (same subpixel picked for every sample). How: the reference picks, for a
    sample of phase ``w``, the window offset whose phase shift is circularly nearest to
    ``want = (t_k − w) mod 1`` with ``t_k = (k + ½) / N``, from a table that depends only
    on the colour channel and the cell class (away from the panel edges). With ``Q``
    phase bins (``Q`` a multiple of ``2N``, so ``t_k · Q`` is an integer) and
    ``w_q = floor(w · Q)``, ``want`` lies in bin ``(t_k · Q − 1 − w_q) mod Q``; one lookup
    table per class gives the offset of every bin. The few samples whose bin holds a
    decision boundary (about 0.2 %), and the samples within the search window of the
    panel's edges, are computed exactly as the reference does, at each step.

    Memory: 4 bytes per sample (``(H/step)·(W/step)·3`` samples: table and bin), 4 bytes
    per sampled pixel, ``(3·cell classes + 1)·2Q·4`` bytes of tables (2.1 MB without
    subpixel cells, 13 MB with 8 cell classes) and about 28 bytes per sample near the
    edges: measured 55 MB for the 1536 × 2048 Portrait panel at step 1 and 15 MB at step
    2; 141 MB / 38 MB for the 2160 × 3840 16″ Gen3. A step then costs about 0.17 s at
    step 1 and 0.035 s at step 2 on the Portrait (benchmarks/bench_lens.py), against
    about 0.75 s for the reference; preparing costs 0.34 s (0.17 s at step 2).

    Parameters
    ----------
    calibration : hol2lfd_qt.lgp.Calibration
        Any model's (subpixel cells included).
    n_views : int
        Views in the quilt the native images are made from.
    step : int
        Sample every ``step``-th row and column (the picture is ``native[::step, ::step]``
        of the full one).

    Raises
    ------
    ParameterError
        ``n_views`` < 1 or ``step`` < 1.
    """

    def __init__(self, calibration, n_views: int, *, step: int = 1):
        _check_views(n_views)
        if not (isinstance(step, int) and step >= 1):
            raise ParameterError(f"step must be a positive integer, got {step!r}", field="step")
        self.calibration, self.n_views, self.step = calibration, int(n_views), step
        h, w = calibration.screen_h, calibration.screen_w
        offsets = search_window(calibration, n_views)
        self._p = 2 * -(-LENS_BINS // (2 * n_views))
        q = self._q = n_views * self._p
        py, px = self._periods = cell_periods(calibration)
        self._rows, self._cols = np.arange(0, h, step), np.arange(0, w, step)
        self.shape = (len(self._rows), len(self._cols), 3)
        self._tables: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        shifts = {}
        lut = np.full((3 * py * px + 1, 2 * q), _AMBIGUOUS, np.int32)
        for ch in range(3):
            for r0 in range(min(py, h)):
                for c0 in range(min(px, w)):
                    tid = (ch * py + r0) * px + c0
                    shifts[ch, r0, c0] = class_shifts(calibration, ch, r0, c0, offsets)
                    table, flat = self._table(shifts[ch, r0, c0], offsets)
                    self._tables[tid] = table, flat
                    lut[tid] = np.tile(_bin_lut(table, flat, q), 2)
        self._lut = lut.reshape(-1)
        self._rowcol = (self._rows[:, None] * w + self._cols[None, :]).astype(np.int32) * 3
        self._pre, edge_w = self._sample_keys(offsets)
        self._border = self._border_groups(offsets, shifts, edge_w)

    def _table(self, shift, offsets):
        """The sorted table of ``shift`` and its offsets as flat native-image steps."""
        table, table_offsets = _sorted_table(shift, offsets)
        flat = (table_offsets[:, 0] * self.calibration.screen_w + table_offsets[:, 1]) * 3
        return table, flat.astype(np.int32)

    def _edge_masks(self, offsets):
        """Sampled rows and columns whose search window leaves the panel."""
        h, w = self.calibration.screen_h, self.calibration.screen_w
        hy, hx = int(np.abs(offsets[:, 0]).max()), int(np.abs(offsets[:, 1]).max())
        rows, cols = self._rows, self._cols
        return (rows < hy) | (rows > h - 1 - hy), (cols < hx) | (cols > w - 1 - hx)

    def _sample_keys(self, offsets):
        """Per sample ``table · 2Q + (Q − 1 − w_q)`` (int32), and the phases of the edge
        samples (whose table is the all-ambiguous one)."""
        cal, q = self.calibration, self._q
        py, px = self._periods
        row_edge, col_edge = self._edge_masks(offsets)
        edge = row_edge[:, None] | col_edge[None, :]
        cells = cell_map(cal)
        pre = np.empty(self.shape, np.int32)
        edge_w = []
        for ch in range(3):
            phase = view_phase(cal, ch, cells)[:: self.step, :: self.step]
            wq = np.clip(np.floor(phase * q), 0, q - 1).astype(np.int32)
            tid = (ch * py + self._rows[:, None] % py) * px + self._cols[None, :] % px
            tid = np.where(edge, 3 * py * px, tid)
            pre[..., ch] = tid * (2 * q) + (q - 1 - wq)
            edge_w.append(phase[edge])
        return pre, edge_w

    def _border_groups(self, offsets, shifts, edge_w):
        """``(sample indices, phases, table, flat offsets, flat sources)`` of the edge
        samples, one group per channel, cell class and part of the window on the panel."""
        cal = self.calibration
        h, w = cal.screen_h, cal.screen_w
        hy, hx = int(np.abs(offsets[:, 0]).max()), int(np.abs(offsets[:, 1]).max())
        py, px = self._periods
        row_edge, col_edge = self._edge_masks(offsets)
        ii, jj = np.nonzero(row_edge[:, None] | col_edge[None, :])
        r, c = self._rows[ii], self._cols[jj]
        lo_y, hi_y = np.maximum(-hy, -r), np.minimum(hy, h - 1 - r)
        lo_x, hi_x = np.maximum(-hx, -c), np.minimum(hx, w - 1 - c)
        keys = np.stack([r % py, c % px, lo_y, hi_y, lo_x, hi_x], axis=1)
        uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        groups = []
        for ch in range(3):
            for g, (r0, c0, dy_lo, dy_hi, dx_lo, dx_hi) in enumerate(uniq.tolist()):
                members = np.flatnonzero(inverse == g)
                keep = (
                    (offsets[:, 0] >= dy_lo)
                    & (offsets[:, 0] <= dy_hi)
                    & (offsets[:, 1] >= dx_lo)
                    & (offsets[:, 1] <= dx_hi)
                )
                table, flat = self._table(shifts[ch, r0, c0][keep], offsets[keep])
                pixel = ii[members] * self.shape[1] + jj[members]
                src = self._rowcol.reshape(-1)[pixel] + ch
                groups.append((pixel * 3 + ch, edge_w[ch][members], table, flat, src))
        return groups

    def view(self, native: np.ndarray, alpha_deg: float) -> np.ndarray:
        """What an eye at ``alpha_deg`` sees on ``native``, at every ``step``-th row and
        column.

        Parameters
        ----------
        native : numpy.ndarray
            (screen_h, screen_w, 3) panel image from :func:`native_image`.
        alpha_deg : float
            Horizontal viewing angle in degrees.

        Returns
        -------
        numpy.ndarray
            ``self.shape``, the dtype of ``native``.

        Raises
        ------
        ParameterError
            For a native image of the wrong shape or a non-finite angle.
        """
        cal = self.calibration
        native = np.ascontiguousarray(_check_native(native, cal))
        _check_angle(alpha_deg)
        k = view_for_angle(alpha_deg, view_cone_deg=cal.view_cone_deg, n_views=self.n_views)
        target = (k + 0.5) / self.n_views
        off = self._lut.take(self._pre + (2 * k + 1) * (self._p // 2))
        ambiguous = np.flatnonzero(off == _AMBIGUOUS)
        off += self._rowcol[:, :, None]
        off += np.arange(3, dtype=np.int32)
        flat = native.reshape(-1)
        out = flat.take(off, mode="clip")
        out_flat = out.reshape(-1)
        for idx, phase, table, steps, src in self._border:
            pick = _pick(table, np.mod(target - phase, 1.0))
            out_flat[idx] = flat[src + steps[pick]]
        self._fix_ambiguous(out_flat, flat, ambiguous, target)
        return out

    def _fix_ambiguous(self, out_flat, flat, ambiguous, target) -> None:
        """Compute the interior samples whose bin holds a decision boundary exactly."""
        cal, two_q = self.calibration, 2 * self._q
        py, px = self._periods
        tids = self._pre.reshape(-1)[ambiguous] // two_q
        inside = tids != 3 * py * px
        ambiguous, tids = ambiguous[inside], tids[inside]
        for tid in np.unique(tids).tolist():
            idx = ambiguous[tids == tid]
            ch = tid // (py * px)
            pixel = idx // 3
            rows = self._rows[pixel // self.shape[1]]
            cols = self._cols[pixel % self.shape[1]]
            table, steps = self._tables[tid]
            pick = _pick(table, np.mod(target - _phase_at(cal, ch, rows, cols), 1.0))
            out_flat[idx] = flat[self._rowcol.reshape(-1)[pixel] + ch + steps[pick]]


def _bin_lut(table: np.ndarray, steps: np.ndarray, q: int) -> np.ndarray:
    """For each of ``q`` bins of the wanted shift, the flat step of the nearest entry of
    ``table``, or ``_AMBIGUOUS`` where the pick changes within the bin (or its margin)
    and in the first and last bins (where the wrap of ``mod`` can move ``want`` across
    the circle)."""
    j = np.arange(q, dtype=np.float64)
    lo = _pick(table, j / q - _MARGIN)
    hi = _pick(table, (j + 1) / q + _MARGIN)
    out = np.where(lo == hi, steps[lo], _AMBIGUOUS).astype(np.int32)
    out[[0, -1]] = _AMBIGUOUS
    return out


def _phase_at(calibration, channel: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """:func:`~hol2lfd_qt.quilt.native.view_phase` at array rows ``rows`` and columns
    ``cols`` only (the same floating-point operations, so the same values)."""
    a = coordinate_at(calibration, channel, cols, calibration.screen_h - 1 - rows)
    a = a * calibration.pitch_prime
    a = a - calibration.center
    w = a - np.floor(a)
    if calibration.inv_view:
        w = 1.0 - w
    return np.clip(w, 0.00001, 0.999999)


def prepare_lens(calibration, n_views, *, side: int | None = None) -> LensModel:
    """The virtual lens of ``calibration`` for a quilt of ``n_views`` views, prepared once
    (it does not depend on the quilt's pixels).

    Parameters
    ----------
    calibration : hol2lfd_qt.lgp.Calibration
        The display's calibration.
    n_views : int or QuiltLayout
        The number of views, or the quilt's layout.
    side : int, optional
        Longest side wanted for the pictures: every ``ceil(max(H, W) / side)``-th row and
        column is sampled (full resolution when omitted).

    Returns
    -------
    LensModel

    Raises
    ------
    ParameterError
        ``n_views`` < 1 or ``side`` < 1.
    """
    n = int(getattr(n_views, "n_views", n_views))
    step = 1
    if side is not None:
        if not (isinstance(side, int) and side >= 1):
            raise ParameterError(f"side must be a positive integer, got {side!r}", field="side")
        step = max(1, -(-max(calibration.screen_h, calibration.screen_w) // side))
    return _cached_lens(calibration, n, step)


@functools.lru_cache(maxsize=2)
def _cached_lens(calibration, n_views: int, step: int) -> LensModel:
    return LensModel(calibration, n_views, step=step)


def virtual_lens_view(
    native: np.ndarray, calibration, n_views: int, alpha_deg: float
) -> np.ndarray:
    """The picture an eye at horizontal angle ``alpha_deg`` sees on ``native``.

    Equal to :func:`virtual_lens_view_reference`; computed with a :class:`LensModel`
    (the last two prepared by :func:`prepare_lens` are kept, so a second angle costs only
    the step).

    Parameters
    ----------
    native : numpy.ndarray
        (screen_h, screen_w, 3) panel image from :func:`native_image`.
    calibration : hol2lfd_qt.lgp.Calibration
        Any model's (subpixel cells included).
    n_views : int
        Views in the quilt the native image was made from.
    alpha_deg : float
        Horizontal viewing angle in degrees (0 = straight on; ±viewCone/2 at the edges).

    Returns
    -------
    numpy.ndarray
        Same shape and dtype as ``native``: at ``alpha_deg = α_k`` tile k as the panel
        shows it (letterboxed, at panel resolution).

    Raises
    ------
    ParameterError
        For a native image of the wrong shape, ``n_views`` < 1 or a non-finite angle.
    """
    native = _check_native(native, calibration)
    _check_views(n_views)
    _check_angle(alpha_deg)
    return prepare_lens(calibration, n_views).view(native, alpha_deg)
