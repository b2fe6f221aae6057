"""The per-view, per-colour chain of the fast engine's perspective views.

Steps 3–6 of docs/fast_engine.md ("Perspective"), arranged so that every FFT runs along
the contiguous axis of its array and nothing is transformed twice within a sweep:

* **y spectrum of the window rows** (:func:`y_spectrum`): the window rows (Hann along y
  with ``apod``) placed at the start of an N_G,y array and transformed along y, the band
  rows kept — per hologram column, computed once for the columns a view needs and kept
  (a :class:`Strip` per colour and window rows); a view's own place in its G array is a
  phase ramp on those bins (the shift theorem), folded into the y weights.
* **x chain** (:func:`x_chain`): the view's columns of the strip (Hann along x) in the
  N_G,x array, one forward FFT per band row, × T_res × the x and y weights (one pass in
  row blocks), the inverse FFT on N_b,x, the x chirp and the Fresnel FFT.
* **y chain** (:func:`y_chain`): the output columns the grid reads, transposed, the
  inverse FFT on N_b,y, the y chirp, the Fresnel FFT and the intensity of the rows the
  grid reads (x by y).

The Fresnel chains along x and y commute (docs/fast_engine.md), so doing x first on the
band rows equals the former y-first order to float rounding.
"""

from __future__ import annotations

import math

import numpy as np

from hol2lfd_qt.optics.engines import sampling as sm
from hol2lfd_qt.optics.kernels.backend import fft, fft_backend, parallel_rows

#: hologram columns per block of the y-spectrum strip (computed on demand, kept)
STRIP_BLOCK = 128
#: extra row elements of the chains' arrays: a row stride of a multiple of 4 KiB (rows
#: of 1024, 1536 or 2048, frequent at 2048²) makes the batched row FFTs 2.4× slower here
PAD = 8
#: rows per block of the chains: small enough for the block's buffers to stay in cache,
#: large enough that the per-call work outweighs the interpreter and the GIL (the colours
#: run in parallel threads); 128 was fastest at 2048² and 4096² (64–256 tried)
ROW_BLOCK = 128


class Strip:
    """The y spectrum (band rows) of one colour's window rows, per hologram column.

    Parameters
    ----------
    nb : int
        Band rows kept.
    width : int
        Hologram columns.
    """

    def __init__(self, nb: int, width: int):
        self.s = np.empty((nb, width), dtype=np.complex64)
        self.done = np.zeros(-(-width // STRIP_BLOCK), dtype=bool)

    @property
    def nbytes(self) -> int:
        """Bytes held (for the engine cache's budget).

        Returns
        -------
        int
            The strip's bytes.
        """
        return int(self.s.nbytes)


def y_spectrum(pv, win, c: int, plan_y: dict, nw: int, cols=None) -> np.ndarray:
    """The band rows of the y FFT of the window rows, for the window's columns.

    The rows sit at the start of the N_G,y array; :func:`y_ramp` moves them to the view's
    place. Column blocks not yet computed for this colour and these rows are computed
    and kept.

    Parameters
    ----------
    pv : PerspectiveViews
        Supplies the engine (hologram, config, cache).
    win : Window
        The NRSH aperture window.
    c : int
        Colour (channel) index.
    plan_y : dict
        The y plan of :func:`~hol2lfd_qt.optics.engines.perspective_plan.axis_plan`.
    nw : int
        FFT threads.
    cols : (int, int) or None
        First and last hologram column to have computed (default: the window's).

    Returns
    -------
    complex64 ndarray (nb_y, win.cols)
        A view of the kept strip (the window's columns).
    """
    holo = pv.e.hologram
    ng, nb, k_lo = plan_y["N"], plan_y["nb"], plan_y["k_lo"]
    apod = bool(pv.e.config.apod)
    key = ("strip", c, win.first_row, win.rows, ng, k_lo, nb, apod)
    strip = pv.e.cache.get(key)
    if strip is None:  # one strip per colour: the one of other rows or sizes goes
        old = pv.strip_keys.get(c)
        if old is not None and old != key:
            pv.e.cache.pop(old)
        strip = pv.e.cache.put(key, Strip(nb, holo.shape[1]))
        pv.strip_keys[c] = key
    first, last = (win.first_col, win.last_col) if cols is None else cols
    b0, b1 = first // STRIP_BLOCK, last // STRIP_BLOCK + 1
    todo = np.nonzero(~strip.done[b0:b1])[0] + b0
    if todo.size:
        hy = np.hanning(win.rows).astype(np.float32) if apod else None
        runs = np.split(todo, np.nonzero(np.diff(todo) > 1)[0] + 1)
        for run in runs:
            a = int(run[0]) * STRIP_BLOCK
            b = min(int(run[-1] + 1) * STRIP_BLOCK, holo.shape[1])
            _strip_columns(strip.s, holo.field, c, win, hy, a, b, plan_y, nw)
            strip.done[run] = True
    return strip.s[:, win.first_col : win.last_col + 1]


def _strip_columns(s, field, c, win, hy, a, b, plan_y, nw):
    """Columns a:b of the strip, STRIP_BLOCK × 4 at a time: the window rows read row by
    row (the hologram's order), × Hann y, transposed (blocked) into a zeroed
    (cols, N_G,y) array, FFT along its rows, the band bins transposed back."""
    import ducc0

    ng, nb, k_lo = plan_y["N"], plan_y["nb"], plan_y["k_lo"]
    rs = slice(win.first_row, win.last_row + 1)
    step = 4 * STRIP_BLOCK
    tmp = padded((min(step, b - a), ng), zero=True)
    for a0 in range(a, b, step):
        a1 = min(a0 + step, b)
        t = tmp[: a1 - a0]
        rows = np.array(field[rs, a0:a1, c], dtype=np.complex64)  # (rows, cols)
        if hy is not None:
            rows *= hy[:, None]
        t[:, win.rows :] = 0
        ducc0.misc.transpose(rows.T, t[:, : win.rows], nthreads=nw)
        fft(t, 1, nw=nw)
        for s0, s1, d0, d1 in sm.mod_pieces(k_lo, nb, ng):
            ducc0.misc.transpose(t[:, s0:s1].T, s[d0:d1, a0:a1], nthreads=nw)


def y_ramp(win, plan_y: dict) -> np.ndarray:
    """The y weights × the shift-theorem ramp that moves the strip's rows (placed at the
    start of the G array) to the view's place ``first_row − base``.

    Parameters
    ----------
    win : Window
        The NRSH aperture window.
    plan_y : dict
        The y plan.

    Returns
    -------
    complex64 ndarray (nb_y,)
        Weights of the band rows.
    """
    r0 = win.first_row - plan_y["base"]
    k = plan_y["k_lo"] + np.arange(plan_y["nb"])
    ramp = np.exp(-2j * np.pi * ((k * r0) % plan_y["N"]) / plan_y["N"])
    return (plan_y["weights"] * ramp).astype(np.complex64)


def padded(shape: tuple[int, int], *, zero: bool = False) -> np.ndarray:
    """A complex64 (rows, cols) array whose rows are :data:`PAD` elements apart beyond
    ``cols`` (no row stride of a multiple of 4 KiB for the row FFTs).

    Parameters
    ----------
    shape : (int, int)
        (rows, cols).
    zero : bool
        Zero-filled.

    Returns
    -------
    complex64 ndarray
        A (rows, cols) view with row stride cols + PAD.
    """
    rows, cols = shape
    make = np.zeros if zero else np.empty
    return make((rows, cols + PAD), dtype=np.complex64)[:, :cols]


def row_fft():
    """``c2c(a, out, inverse)``: single-threaded FFTs along the rows of ``a`` into ``out``
    (may be ``a``; inverse divided by the length), bound once to the backend of
    :func:`~hol2lfd_qt.optics.kernels.backend.fft` (the chains call it per row block).

    Returns
    -------
    callable
        ``c2c(a, out, inverse)``.
    """
    if fft_backend() == "ducc0":
        import ducc0

        c2c = ducc0.fft.c2c

        def run(a, out, inverse):
            c2c(a, axes=(1,), forward=not inverse, inorm=2 if inverse else 0, out=out)

        return run
    return lambda a, out, inverse: fft(a, 1, inverse=inverse, nw=1, out=out)


def x_chain(pv, win, c: int, plans, tres: np.ndarray, ys: np.ndarray, nw: int) -> np.ndarray:
    """The x chain on the band rows, in blocks of rows that stay in cache: the strip's
    window columns (× Hann x) in the N_G,x array, FFT, × T_res × weights on the band,
    inverse FFT on N_b,x, × chirp, the Fresnel FFT.

    Parameters
    ----------
    pv : PerspectiveViews
        Supplies the engine and the work arrays.
    win : Window
        The NRSH aperture window.
    c : int
        Colour (channel) index.
    plans : (dict, dict)
        The y and x plans.
    tres : complex64 ndarray
        T_res of this colour on the G array, centred.
    ys : complex64 ndarray (nb_y, win.cols)
        :func:`y_spectrum`.
    nw : int
        Threads.

    Returns
    -------
    complex64 ndarray (nb_y, N_b,x)
        The field on the Fresnel x bins, per band row (a kept work array).
    """
    plan_y, plan_x = plans
    nby, ngx, nbx, nbx_ = plan_y["nb"], plan_x["N"], plan_x["Nb"], plan_x["nb"]
    c0, c1 = win.first_col - plan_x["base"], win.first_col - plan_x["base"] + win.cols
    hx = np.hanning(win.cols).astype(np.float32) if pv.e.config.apod else None
    work = pv.scratch(c, "xwork", (nby, nbx + PAD))[:, :nbx]
    tband = sm.take_mod(
        sm.take_mod(tres, plan_y["k_lo"] + plan_y["N"] // 2, nby, axis=0, view=True),
        plan_x["k_lo"] + ngx // 2,
        nbx_,
        axis=1,
        view=True,
    )
    wy, wx, chx = y_ramp(win, plan_y)[:, None], plan_x["weights"], plan_x["chirp"]
    xpieces = sm.mod_pieces(plan_x["k_lo"], nbx_, ngx)
    c2c = row_fft()

    def rows(r0_, r1_):
        # the forward FFT is out of place: its input keeps its zeros outside the window
        inb = padded((ROW_BLOCK, ngx), zero=True)
        f = padded((ROW_BLOCK, ngx))
        for b0 in range(r0_, r1_, ROW_BLOCK):
            b1 = min(b0 + ROW_BLOCK, r1_)
            m = b1 - b0
            dst = inb[:m, c0:c1]
            np.multiply(ys[b0:b1], wy[b0:b1], out=dst)  # the y weights: per band row
            if hx is not None:
                dst *= hx
            c2c(inb[:m], f[:m], False)
            wb = work[b0:b1]
            for s0, s1, d0, d1 in xpieces:  # T_res × x weights on the band
                np.multiply(f[:m, s0:s1], tband[b0:b1, d0:d1], out=wb[:, d0:d1])
            wb[:, :nbx_] *= wx
            wb[:, nbx_:] = 0
            c2c(wb, wb, True)
            wb *= chx
            c2c(wb, wb, True)

    parallel_rows(rows, nby, nw)
    return work


def y_chain(pv, c: int, plans, xw: np.ndarray, nw: int):
    """The y chain on the output columns the grid reads, in blocks of columns that stay
    in cache: transposed onto N_b,y, inverse FFT, × chirp, the Fresnel FFT; the
    intensity of the rows the grid reads.

    Parameters
    ----------
    pv : PerspectiveViews
        Supplies the work arrays.
    c : int
        Colour (channel) index.
    plans : (dict, dict)
        The y and x plans.
    xw : complex64 ndarray (nb_y, N_b,x)
        :func:`x_chain`.
    nw : int
        Threads.

    Returns
    -------
    (float32 ndarray (kx_n, ky_n), (ky_lo, ky_n, kx_lo, kx_n))
        Intensity (x by y) and the bin spans it covers.
    """
    import ducc0

    plan_y, plan_x = plans
    nby, nby_, nbx = plan_y["Nb"], plan_y["nb"], plan_x["Nb"]
    kx_lo, kx_n = sm.index_span(*plan_x["interp"][:2], nbx)
    ky_lo, ky_n = sm.index_span(*plan_y["interp"][:2], nby)
    chy = plan_y["chirp"]
    inten = np.empty((kx_n, ky_n), dtype=np.float32)
    yp = sm.mod_pieces(ky_lo, ky_n, nby)
    c2c = row_fft()

    def cols(r0_, r1_):
        f = padded((ROW_BLOCK, nby))
        for b0 in range(r0_, r1_, ROW_BLOCK):
            b1 = min(b0 + ROW_BLOCK, r1_)
            m = b1 - b0
            for u0, u1, e0, e1 in sm.mod_pieces(kx_lo + b0, m, nbx):
                ducc0.misc.transpose(xw[:, u0:u1].T, f[e0:e1, :nby_])
            f[:m, nby_:] = 0
            c2c(f[:m], f[:m], True)
            f[:m] *= chy
            c2c(f[:m], f[:m], True)
            for u0, u1, e0, e1 in yp:
                dst = inten[b0:b1, e0:e1]
                np.abs(f[:m, u0:u1], out=dst)
                np.multiply(dst, dst, out=dst)

    parallel_rows(cols, kx_n, nw)
    return inten, (ky_lo, ky_n, kx_lo, kx_n)


def resample(lam: float, plans, inten: np.ndarray, spans) -> np.ndarray:
    """Step 6: scale (the inverse FFTs' normalisations, p_b/sqrt(λ|z_e|) per axis) and
    interpolate the (x by y) intensity linearly onto the output grid: two sparse
    products, each of a CSR matrix with a C-ordered array.

    Parameters
    ----------
    lam : float
        Wavelength, metres.
    plans : (dict, dict)
        The y and x plans.
    inten : float32 ndarray (kx_n, ky_n)
        :func:`y_chain`'s intensity.
    spans : tuple
        :func:`y_chain`'s bin spans.

    Returns
    -------
    float32 ndarray (rows, cols)
        The intensity on the output grid.
    """
    import ducc0

    plan_y, plan_x = plans
    nby, nbx = plan_y["Nb"], plan_x["Nb"]
    ky_lo, ky_n, kx_lo, kx_n = spans
    scale = (
        (nby * nby / plan_y["N"])
        * (nbx * nbx / plan_x["N"])
        * plan_x["p_b"]
        * plan_y["p_b"]
        / (lam * math.sqrt(abs(plan_x["z_e"] * plan_y["z_e"])))
    )
    ky0, ky1, wy = plan_y["interp"]
    kx0, kx1, wx = plan_x["interp"]
    mx = sm.interp_matrix((kx0 - kx_lo) % nbx, (kx1 - kx_lo) % nbx, wx, kx_n, scale=scale**2)
    my = sm.interp_matrix((ky0 - ky_lo) % nby, (ky1 - ky_lo) % nby, wy, ky_n)
    a = np.asarray(mx @ inten, dtype=np.float32)  # (cols, ky_n)
    at = np.empty((ky_n, a.shape[0]), dtype=np.float32)
    ducc0.misc.transpose(a.T, at)
    return np.asarray(my @ at, dtype=np.float32)
