"""The fast engine's orthographic (physical) views: exact, by a kept column pass.

A view keeps the reference's band (same bins, same Hann weights) of the zero-padded
spectrum times the float64-phase transfer function and evaluates its inverse transform on
an ``oversample`` (2) × band-width grid over the padded period. The transform is
separable and the band's rows do not depend on θ: once per colour (and φ, ψ) the column
half is done for every spectrum column and kept (:class:`ColumnPass`); a view is one row
FFT per output row of its band's columns. The samples are the full-size reconstruction at
the coarse grid's cell centres, equal to it to float rounding (docs/fast_engine.md).
ψ = 0 views are the plain reconstruction from the kept spectrum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.engines.sampling import mod_pieces, round_up
from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.backend import fast_len, fft, map_threads, parallel_rows, workers
from hol2lfd_qt.optics.kernels.cache import Recent
from hol2lfd_qt.progress import Progress

#: rows per block when the transfer function is built (bounds the float64 temporaries)
_TBLOCK = 128
#: spectrum columns per batch of the column pass's inverse FFT
_CCHUNK = 1024
#: output rows per block of a view's row pass (its work arrays: 2 × _RBLOCK × Mx per thread)
_RBLOCK = 256


@dataclass(frozen=True, eq=False)
class ColumnPass:
    """The θ-independent half of orthographic views at one (colour, φ, ψ, grid).

    Attributes
    ----------
    rows : int ndarray
        FFT-order spectrum rows of the band.
    g : complex64 ndarray (keep_y, Nx)
        For every padded-spectrum column: the band's rows × transfer function × fy
        weights and phases, inverse-transformed over y.
    keep_y : int
        Output rows kept.
    """

    rows: np.ndarray
    g: np.ndarray
    keep_y: int

    @property
    def nbytes(self) -> int:
        """Bytes held (for the engine's cache budget)."""
        return int(self.g.nbytes + self.rows.nbytes)


def transfer_block(
    fy: np.ndarray, fx: np.ndarray, *, wavelength_m: float, distance_m: float
) -> np.ndarray:
    """The float64-phase ASM transfer function on the grid ``fy`` × ``fx``.

    Parameters
    ----------
    fy, fx : float64 ndarray
        Frequency vectors, 1/m (NRSH's sign convention).
    wavelength_m, distance_m : float
        λ and z, metres.

    Returns
    -------
    complex64 ndarray (len(fy), len(fx))
        Evanescent entries 0; the phase is reduced to [−π, π] in float64 before cos/sin
        in float32.
    """
    inv = 1.0 / (wavelength_m * wavelength_m)
    arg = inv - (fx[None, :] * fx[None, :] + fy[:, None] * fy[:, None])
    ok = arg > 0
    phase = np.sqrt(np.maximum(arg, 0.0, out=arg), out=arg)
    phase *= -2.0 * np.pi * distance_m
    turns = np.rint(phase * (0.5 / np.pi))
    phase -= turns * (2.0 * np.pi)
    ph32 = phase.astype(np.float32)
    del phase, turns
    blk = np.empty(ph32.shape, dtype=np.complex64)
    np.cos(ph32, out=blk.real)
    np.sin(ph32, out=blk.imag)
    blk[~ok] = 0
    return blk


#: ψ values whose column passes an engine keeps (the current one and the one before)
PSI_KEPT = 2


class OrthographicViews:
    """Orthographic views of a :class:`~hol2lfd_qt.optics.engines.fast.FastEngine`'s
    hologram; its arrays live in the engine's cache (``engine.cache``).

    Parameters
    ----------
    engine : FastEngine
        Supplies ``hologram``, ``config``, ``distance_m``, ``threads``, ``cache`` and
        ``oversample_for(view)``.
    """

    def __init__(self, engine):
        self.e = engine
        #: the ψ whose column passes are kept (at most :data:`PSI_KEPT`)
        self.psi_kept = Recent(PSI_KEPT)

    # -- geometry ---------------------------------------------------------------------
    def grid(self, aperture_deg: float) -> tuple[int, int]:
        """(My, Mx): the sub-band array size over the padded period for aperture ψ (deg).

        Parameters
        ----------
        aperture_deg : float
            ψ, degrees.

        Returns
        -------
        (int, int)
            (My, Mx).
        """
        holo = self.e.hologram
        ny, nx = self.e.padded_shape
        px, py = holo.pitch
        s = math.sin(math.radians(aperture_deg)) / min(holo.wavelengths)
        step = 4 if self.e.config.zero_pad else 2
        o = self.e.oversample_for("orthographic")
        mx = min(nx, round_up(fast_len(o * (2 * s * nx * px + 2)), step))
        my = min(ny, round_up(fast_len(o * (2 * s * ny * py + 2)), step))
        return my, mx

    def layout(self, a_deg: float):
        """((My, Mx) grid, (rows, cols) output cells, first sample position, cell size in
        hologram pixels) for aperture ψ: the hologram region split into equal cells, one
        sample at the centre of each.

        Parameters
        ----------
        a_deg : float
            ψ, degrees.

        Returns
        -------
        tuple
            ((My, Mx), (rows, cols), (y0, x0), (cy, cx)), positions and cell sizes in
            hologram pixels.
        """
        h, w = self.e.hologram.shape
        my, mx = self.grid(a_deg)
        f = 2 if self.e.config.zero_pad else 1
        n_out_y, n_out_x = my // f, mx // f
        cy, cx = h / n_out_y, w / n_out_x
        return (my, mx), (n_out_y, n_out_x), (-0.5 + 0.5 * cy, -0.5 + 0.5 * cx), (cy, cx)

    # -- kept arrays ------------------------------------------------------------------
    def spectrum(self, c: int) -> np.ndarray:
        """The padded spectrum of colour ``c`` × the float64-phase transfer function
        (kept in the cache; ψ = 0 views): pruned forward passes and the cached T.

        Parameters
        ----------
        c : int
            Colour (channel) index.

        Returns
        -------
        complex64 ndarray (Ny, Nx)
            The padded spectrum × T, FFT order (read-only, kept).
        """

        def build():
            holo = self.e.hologram
            h, w = holo.shape
            oy, ox = prop.asm_offset((h, w), self.e.config.zero_pad)
            spec = np.zeros(self.e.padded_shape, dtype=np.complex64)
            spec[oy : oy + h, ox : ox + w] = holo.channel(c)
            fft(spec[:, ox : ox + w], 0)
            fft(spec, 1)
            if self.e.distance_m != 0:
                prop.multiply_transfer(
                    spec,
                    holo.pitch,
                    wavelength_m=holo.wavelengths[c],
                    distance_m=self.e.distance_m,
                    float64_phase=True,
                )
            return spec

        return self.e.cache.get_or_build(("spec", c), build)

    def yspectrum(self, c: int, nw: int) -> np.ndarray:
        """(Ny, w) complex64: the padded columns of colour ``c`` transformed along y.

        Parameters
        ----------
        c : int
            Colour (channel) index.
        nw : int
            FFT threads.

        Returns
        -------
        complex64 ndarray (Ny, w)
            The padded columns' y-transform (read-only, kept).
        """

        def build():
            holo = self.e.hologram
            h, w = holo.shape
            oy, _ = prop.asm_offset((h, w), self.e.config.zero_pad)
            ys = np.zeros((self.e.padded_shape[0], w), dtype=np.complex64)
            ys[oy : oy + h] = holo.field[:, :, c]
            return fft(ys, 0, nw=nw)

        return self.e.cache.get_or_build(("yspec", c), build)

    def keeps_yspectra(self) -> bool:
        """Whether the y-spectra of all colours are kept (so another φ or ψ only redoes
        the column pass): when together they take at most half the engine's cache
        budget. Otherwise (16K holograms: 4 GiB a colour) each column pass transforms
        the padded columns in chunks and keeps only the band's rows.

        Returns
        -------
        bool
            True to keep them.
        """
        ny = self.e.padded_shape[0]
        w = self.e.hologram.shape[1]
        return self.e.hologram.channels * ny * w * 8 <= self.e.cache.budget // 2

    def _fill_band_rows(self, sb: np.ndarray, c: int, k0: int, nw: int) -> None:
        """Write the y-spectrum rows k0, k0+1, … (signed, modulo Ny) of colour ``c``'s
        padded columns into ``sb[:, ox:ox+w]``: from the kept y-spectrum, or chunk by
        chunk of :data:`_CCHUNK` columns without keeping it."""
        holo = self.e.hologram
        h, w = holo.shape
        ny = self.e.padded_shape[0]
        oy, ox = prop.asm_offset((h, w), self.e.config.zero_pad)
        pieces = list(mod_pieces(k0, sb.shape[0], ny))
        if self.keeps_yspectra():
            ys = self.yspectrum(c, nw)
            for s0, s1, d0, d1 in pieces:
                sb[d0:d1, ox : ox + w] = ys[s0:s1]
            return
        work = np.empty((ny, _CCHUNK), dtype=np.complex64)
        for a0 in range(0, w, _CCHUNK):
            a1 = min(a0 + _CCHUNK, w)
            blk = work[:, : a1 - a0]
            blk[:oy] = 0
            blk[oy + h :] = 0
            blk[oy : oy + h] = holo.field[:, a0:a1, c]
            fft(blk, 0, nw=nw)
            for s0, s1, d0, d1 in pieces:
                sb[d0:d1, ox + a0 : ox + a1] = blk[s0:s1]

    def column_pass(self, c, *, v_angle_deg, aperture_deg, my, start, keep_y, nw) -> ColumnPass:
        """The column pass of colour ``c`` for views at (φ, ψ) on an ``my``-row grid whose
        first sample is at ``start`` (kept): the band rows of the y-spectrum transformed
        along x (the padded spectrum on those rows) × the transfer function × the fy
        weights and phases × each column's shift-theorem phase for ``start[1]``,
        inverse-transformed along y; its first ``keep_y`` rows.

        Parameters
        ----------
        c : int
            Colour (channel) index.
        v_angle_deg : float
            φ, vertical view angle, degrees.
        aperture_deg : float
            ψ, degrees.
        my : int
            Rows of the sub-band grid.
        start : (float, float)
            Hologram (row, col) of the grid's first sample.
        keep_y : int
            Output rows kept.
        nw : int
            FFT threads.

        Returns
        -------
        ColumnPass
            The band's rows and the inverse-transformed columns (kept).
        """
        key = ("cols", c, float(v_angle_deg), float(aperture_deg), my, *map(float, start), keep_y)
        self._keep_psi(float(aperture_deg))  # colours may ask from their own threads
        hit = self.e.cache.get(key)
        if hit is not None:
            return hit
        sb, rows = self._band_rows(c, v_angle_deg, aperture_deg, my, start, nw)
        g = np.empty((keep_y, sb.shape[1]), dtype=np.complex64)
        for a0 in range(0, sb.shape[1], _CCHUNK):
            a1 = min(a0 + _CCHUNK, sb.shape[1])
            work = np.zeros((my, a1 - a0), dtype=np.complex64)
            work[: rows.size] = sb[:, a0:a1]
            fft(work, 0, inverse=True, nw=nw)
            g[:, a0:a1] = work[:keep_y]
        return self.e.cache.put(key, ColumnPass(rows=rows, g=g, keep_y=keep_y))

    def _keep_psi(self, psi: float) -> None:
        """Mark ψ as the newest; drop the column passes of the ψ beyond :data:`PSI_KEPT`
        (a sweep has one ψ; an engine kept across live changes of ψ would otherwise keep
        every ψ's passes, about 50 MB each at 2048² and 200 MB at 4096²)."""
        dropped = self.psi_kept.use(psi)
        for key in self.e.cache.keys() if dropped else ():
            if key[0] == "cols" and key[3] in dropped:
                self.e.cache.pop(key)

    def _band_rows(self, c, v_deg, a_deg, my, start, nw):
        """(band rows × T × weights × phases, FFT-order row indices) of colour ``c``."""
        holo, cfg, z = self.e.hologram, self.e.config, self.e.distance_m
        ny, nx = self.e.padded_shape
        h, w = holo.shape
        oy, ox = prop.asm_offset((h, w), cfg.zero_pad)
        lam = holo.wavelengths[c]
        _, (y0, y1) = ap.band_limits(
            wavelength_m=lam, h_angle_deg=0.0, v_angle_deg=v_deg, aperture_deg=a_deg
        )
        fy_rows = prop.nrsh_frequencies(ny, holo.pitch[1])
        rows, wr = ap.band_bins(fy_rows, -y1, -y0, apod=cfg.apod)
        kr = np.where(rows >= (ny + 1) // 2, rows - ny, rows)
        phy = np.exp(2j * np.pi * (kr - kr[0]) * ((float(start[0]) + oy) / ny)) * wr * (my / ny)
        phy = phy.astype(np.complex64)
        nr = rows.size
        sb = np.zeros((nr, nx), dtype=np.complex64)
        self._fill_band_rows(sb, c, int(kr[0]), nw)
        fft(sb, 1, nw=nw)
        # shift theorem along x: signed column k × exp(2πi k (start_x + ox)/Nx)
        kx = np.arange(nx)
        kx = np.where(kx >= (nx + 1) // 2, kx - nx, kx)
        phx = np.exp(2j * np.pi * kx * ((float(start[1]) + ox) / nx)).astype(np.complex64)
        fy = fy_rows[rows].astype(np.float64)
        fx = prop.nrsh_frequencies(nx, holo.pitch[0]).astype(np.float64)
        # T depends on fx² and NRSH's grid has f[N−k] = −f[k] (even N): build columns
        # 0…N/2 and mirror them
        half = nx // 2 + 1 if nx % 2 == 0 else nx

        def rows_block(b0):
            b1 = min(b0 + _TBLOCK, nr)
            if z != 0:
                t = transfer_block(fy[b0:b1], fx[:half], wavelength_m=lam, distance_m=z)
                sb[b0:b1, :half] *= t
                if half < nx:
                    sb[b0:b1, half:] *= t[:, nx - half : 0 : -1]
            sb[b0:b1] *= phy[b0:b1, None]
            sb[b0:b1] *= phx[None, :]

        for _ in map_threads(rows_block, range(0, nr, _TBLOCK), nw):
            pass
        return sb, rows

    # -- one view ---------------------------------------------------------------------
    def band(self, c, h_deg, v_deg, a_deg, size, start, keep, nw):
        """(column pass, first signed bin, bin count, x weights, Mx, kept cols) of a view.

        Parameters
        ----------
        c : int
            Colour (channel) index.
        h_deg : float
            θ, degrees.
        v_deg : float
            φ, degrees.
        a_deg : float
            ψ, degrees.
        size : (int, int)
            (My, Mx), the sub-band grid.
        start : (float, float)
            Hologram (row, col) of the grid's first sample.
        keep : (int, int) or None
            Output (rows, cols) kept.
        nw : int
            FFT threads.

        Returns
        -------
        tuple
            (column pass, first signed bin, bin count, x weights (float32, re/im pairs), Mx,
            kept cols).
        """
        holo, cfg = self.e.hologram, self.e.config
        nx = self.e.padded_shape[1]
        my, mx = size
        (x0, x1), _ = ap.band_limits(
            wavelength_m=holo.wavelengths[c],
            h_angle_deg=h_deg,
            v_angle_deg=v_deg,
            aperture_deg=a_deg,
        )
        cols, wc = ap.band_bins(prop.nrsh_frequencies(nx, holo.pitch[0]), x0, x1, apod=cfg.apod)
        keep_y = my if keep is None else keep[0]
        keep_x = mx if keep is None else keep[1]
        cp = self.column_pass(
            c, v_angle_deg=v_deg, aperture_deg=a_deg, my=my, start=start, keep_y=keep_y, nw=nw
        )
        if cols.size > mx or cp.rows.size > my:
            raise ParameterError(
                f"sub-band {cp.rows.size}x{cols.size} larger than the grid {my}x{mx}",
                field="oversample",
            )
        kc = np.where(cols >= (nx + 1) // 2, cols - nx, cols)
        # each column's shift-theorem phase is in the column pass already (up to a
        # constant phase per view): real weights, applied to (re, im) pairs
        w2 = np.repeat((wc * np.float32(mx / nx)).astype(np.float32), 2)
        return cp, int(kc[0]), cols.size, w2, mx, keep_x

    def rows(self, c: int, band, r0: int, r1: int, nw: int, slot=0) -> np.ndarray:
        """Rows ``r0:r1`` of a view of colour ``c``: the band's columns of the column pass ×
        their weights, one inverse FFT along x; the first ``keep_x`` samples, as a view
        into a work array kept per slot (one per thread, shared by the colours, which run
        one after the other) whose input's zero tail is kept (not cleared per view).

        Parameters
        ----------
        c : int
            Colour (channel) index.
        band : tuple
            The view's band (:meth:`band`).
        r0 : int
            First output row.
        r1 : int
            End output row (exclusive).
        nw : int
            FFT threads.
        slot : int
            The thread's work-array slot.

        Returns
        -------
        complex64 ndarray (r1 − r0, keep_x)
            The field on those rows (a view into a kept work array).
        """
        cp, k0, ncols, w2, mx, keep_x = band
        nx = cp.g.shape[1]
        n = r1 - r0
        key = ("obuf", slot)  # colours run one after the other: one pair per slot
        buf = self.e.cache.get(key)
        if buf is None or buf[0].shape[1] != mx or buf[0].shape[0] < n:
            buf = [
                np.zeros((n, mx), dtype=np.complex64),
                np.empty((n, mx), dtype=np.complex64),
                0,
            ]
            self.e.cache.put(key, buf)
        if buf[2] > ncols:  # every row's columns from ``used`` on are zero
            buf[0][:, ncols : buf[2]] = 0
        buf[2] = ncols
        src, dst = buf[0][:n], buf[1][:n]
        gf, sf = cp.g.view(np.float32), src.view(np.float32)
        for s0, s1, d0, d1 in mod_pieces(k0, ncols, nx):
            np.multiply(gf[r0:r1, 2 * s0 : 2 * s1], w2[2 * d0 : 2 * d1], out=sf[:, 2 * d0 : 2 * d1])
        fft(src, 1, inverse=True, nw=nw, out=dst)
        return dst[:, :keep_x]

    def render(self, h_deg: float, v_deg: float, a_deg: float, check):
        """Generator (``Progress("fft", …)`` per colour): the (rows, cols, C) amplitude
        and its (px, py) pitch of the view at (θ, φ) with aperture ψ > 0 (degrees).

        Parameters
        ----------
        h_deg : float
            θ, degrees.
        v_deg : float
            φ, degrees.
        a_deg : float
            ψ, degrees.
        check : callable or None
            The cancel check, called between FFT steps.

        Yields
        ------
        Progress
            "fft" per colour; the generator returns (float32 (rows, cols, C) amplitude, (px,
            py) pitch in metres).
        """
        holo = self.e.hologram
        (my, mx), (n_out_y, n_out_x), start, (cy, cx) = self.layout(a_deg)
        total = holo.channels
        res = np.empty((n_out_y, n_out_x, total), dtype=np.float32)
        threads = max(1, min(self.e.threads, workers()))
        intensity = self.e.config.save_intensity
        # each colour's rows are split between the threads; their FFTs run
        # single-threaded, or with every worker when there is one thread
        nw_fft = 1 if threads > 1 else workers()
        for c in range(total):
            if check:
                check()
            band = self.band(c, h_deg, v_deg, a_deg, (my, mx), start, (n_out_y, n_out_x), workers())

            def rows_of(r0, r1, band=band, c=c):
                slot = r0 * threads // n_out_y
                for b0 in range(r0, r1, _RBLOCK):  # blocks: small work arrays at 16K
                    b1 = min(r1, b0 + _RBLOCK)
                    dst = res[b0:b1, :, c]
                    np.abs(self.rows(c, band, b0, b1, nw_fft, slot=slot), out=dst)
                    if intensity:
                        np.multiply(dst, dst, out=dst)

            parallel_rows(rows_of, n_out_y, threads)
            lam_nm = holo.wavelengths[c] * 1e9
            yield Progress("fft", c + 1, total, f"{lam_nm:g} nm orthographic {my}x{mx}")
            if check:
                check()
        return res, (holo.pitch[0] * cx, holo.pitch[1] * cy)

    def render_full(self, check):
        """Generator: the plain reconstruction (ψ = 0) from the kept spectra; returns the
        (H, W, C) amplitude at the hologram pitch.

        Parameters
        ----------
        check : callable or None
            The cancel check, called between FFT steps.

        Yields
        ------
        Progress
            "fft" twice per colour; the generator returns the float32 (H, W, C) amplitude
            and the hologram pitch.
        """
        h, w = self.e.hologram.shape
        n = self.e.hologram.channels
        oy, ox = prop.asm_offset((h, w), self.e.config.zero_pad)
        out = np.empty((h, w, n), dtype=np.float32)
        for c in range(n):
            if check:
                check()
            spec = self.spectrum(c)
            yield Progress("fft", 2 * c + 1, 2 * n, "spectrum")
            if check:
                check()
            work = fft(spec, 0, inverse=True, out=np.empty_like(spec))
            rows = np.array(work[oy : oy + h], copy=True)
            del work
            u = fft(rows, 1, inverse=True)[:, ox : ox + w]
            np.abs(u, out=out[:, :, c])
            if self.e.config.save_intensity:
                np.multiply(out[:, :, c], out[:, :, c], out=out[:, :, c])
            yield Progress("fft", 2 * c + 2, 2 * n, "ifft")
        return out, self.e.hologram.pitch
