"""The fast engine's perspective views: an exact factorisation, approximate only in sampling.

The ASM transfer function is split into a paraxial (Fresnel) part at a best-fit distance
z_e per axis and a non-paraxial residual, T = T_quad(z_e) · T_res. Per view and colour the
aperture window (NRSH index rules, Hann with ``apod``) is placed in an array just large
enough for the light the residual displaces; a forward FFT pruned to the directions that
can reach the image, × T_res, an inverse FFT of that band on a coarse grid, the Fresnel
chirp and one more FFT whose bins (pitch λ z_e/(N p)) cover the image plus everything
landing beside it, so nothing wraps back in. The intensity is resampled linearly onto the
common output grid. The steps are separable: the y spectrum of the window rows is kept per
hologram column (:mod:`~hol2lfd_qt.optics.engines.perspective_chain`), then the x chain
runs on the band rows and the y chain on the output columns the grid reads.
docs/fast_engine.md gives the derivation and the measured error.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from hol2lfd_qt.optics.engines import perspective_chain as pc
from hol2lfd_qt.optics.engines import sampling as sm
from hol2lfd_qt.optics.engines.perspective_plan import (  # noqa: F401  (re-exported)
    axis_plan,
    residual_transfer,
)
from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.backend import map_threads, workers
from hol2lfd_qt.optics.kernels.cache import Recent
from hol2lfd_qt.progress import Progress, relay
from hol2lfd_qt.progress import drive as _drive

#: T_res grids kept per colour (each up to ~60 MB at 4096²)
TRES_KEPT = 2


class PerspectiveViews:
    """Perspective views of a :class:`~hol2lfd_qt.optics.engines.fast.FastEngine`'s
    hologram; residual transfer functions and work arrays live in ``engine.cache``.

    Parameters
    ----------
    engine : FastEngine
        Supplies ``hologram``, ``config``, ``distance_m``, ``threads``, ``cache`` and
        ``oversample_for(view)``.
    """

    def __init__(self, engine):
        self.e = engine
        #: G array size per (colour, axis, ψ): it only grows within an engine, so a sweep
        #: or a slider reuses one residual transfer function per colour
        self.g_size: dict[tuple, int] = {}
        #: the cache key of each colour's y-spectrum strip (perspective_chain.y_spectrum)
        self.strip_keys: dict[int, tuple] = {}
        #: the T_res grids kept per colour (at most :data:`TRES_KEPT`): an
        #: engine kept across sweeps (the live quilt) does not fill its cache with the
        #: T_res of every ψ it has seen, and going back to the previous sweep reuses its
        self.tres_keys = {c: Recent(TRES_KEPT) for c in range(engine.hologram.channels)}

    def grid(self, aperture_deg: float) -> tuple[int, int]:
        """(rows, cols) of the output grid for aperture ψ (degrees): the perspective
        oversample × the local band width 2 tan ψ/λ_min, at most the hologram's size.

        Parameters
        ----------
        aperture_deg : float
            ψ, degrees.

        Returns
        -------
        (int, int)
            (rows, cols).
        """
        holo = self.e.hologram
        h, w = holo.shape
        px, py = holo.pitch
        lam = min(holo.wavelengths)
        t = math.tan(math.radians(aperture_deg))
        o = self.e.oversample_for("perspective")
        nxo = sm.round_up(int(math.ceil(o * 2 * t * w * px / lam)), 2)
        nyo = sm.round_up(int(math.ceil(o * 2 * t * h * py / lam)), 2)
        return min(h, max(nyo, 2)), min(w, max(nxo, 2))

    def plans(self, win: ap.Window, c: int, a_deg: float):
        """(plan_y, plan_x) of :func:`axis_plan` for a window and colour ``c``.

        Parameters
        ----------
        win : Window
            The NRSH aperture window.
        c : int
            Colour (channel) index.
        a_deg : float
            ψ, degrees.

        Returns
        -------
        (dict, dict)
            The y and x plans of :func:`axis_plan`.
        """
        holo = self.e.hologram
        h, w = holo.shape
        px, py = holo.pitch
        z = self.e.distance_m
        lam = holo.wavelengths[c]
        lam_min = min(holo.wavelengths)
        n_out_y, n_out_x = self.grid(a_deg)
        ty = ((win.first_row * py - (h - 0.5) * py) / z, (win.last_row * py + 0.5 * py) / z)
        tx = ((win.first_col * px - (w - 0.5) * px) / z, (win.last_col * px + 0.5 * px) / z)
        ky, kx = (c, "y", float(a_deg)), (c, "x", float(a_deg))
        # each colour's Fresnel bins at its own Nyquist (λ/λ_min × the common cell)
        common = {"lam": lam, "z": z}
        plan_x = axis_plan(
            n=w,
            i0=win.first_col,
            i1=win.last_col,
            pitch=px,
            other=ty,
            n_out=n_out_x,
            cell_px=(w / n_out_x) * lam / lam_min,
            min_n=self.g_size.get(kx, 0),
            **common,
        )
        plan_y = axis_plan(
            n=h,
            i0=win.first_row,
            i1=win.last_row,
            pitch=py,
            other=tx,
            n_out=n_out_y,
            cell_px=(h / n_out_y) * lam / lam_min,
            min_n=self.g_size.get(ky, 0),
            **common,
        )
        self.g_size[kx], self.g_size[ky] = plan_x["N"], plan_y["N"]
        return plan_y, plan_x

    def tres(self, c: int, shape: tuple[int, int]) -> np.ndarray:
        """The residual transfer function of colour ``c`` on a G array of ``shape``, stored
        centred (signed bin k at index k + N/2), kept in the cache.

        Parameters
        ----------
        c : int
            Colour (channel) index.
        shape : (int, int)
            (N_Gy, N_Gx), the G array.

        Returns
        -------
        complex64 ndarray
            T_res, centred (read-only, kept).
        """
        holo = self.e.hologram

        def build():
            return residual_transfer(
                shape,
                holo.pitch,
                wavelength_m=holo.wavelengths[c],
                distance_m=self.e.distance_m,
                centred=True,
            )

        key = ("tres", c, tuple(shape))
        for old in self.tres_keys[c].use(key):
            self.e.cache.pop(old)
        return self.e.cache.get_or_build(key, build)

    def scratch(self, c: int, name: str, shape: tuple[int, int]) -> np.ndarray:
        """A complex64 work array of ``shape`` kept for (colour, name) and reused by later
        views (contents undefined: the caller clears what must be zero).

        Parameters
        ----------
        c : int
            Colour (channel) index.
        name : str
            The array's role.
        shape : (int, int)
            Its shape.

        Returns
        -------
        complex64 ndarray
            The work array (contents undefined).
        """
        n = int(shape[0]) * int(shape[1])
        key = ("buf", c, name)
        buf = self.e.cache.get(key)
        if buf is None or buf.size < n:
            buf = self.e.cache.put(key, np.empty(n, dtype=np.complex64))
        return buf[:n].reshape(shape)

    def prepare(self, *, aperture_deg: float, h_angles_deg=None, v_angle_deg=0.0, cancel=None):
        """Generator: size the work arrays for the views at ``h_angles_deg`` (default: the
        largest angles that fit, both ways), build their residual transfer functions and
        the y spectrum of their window rows over the columns they span.

        Parameters
        ----------
        aperture_deg : float
            ψ, degrees.
        h_angles_deg : sequence of float or None
            The θ of the views to prepare for (default: the largest that fit, both ways).
        v_angle_deg : float
            φ, vertical view angle, degrees.
        cancel : CancelToken or None
            Checked between FFT steps.

        Yields
        ------
        Progress
            "prepare" per colour.
        """
        holo = self.e.hologram
        if h_angles_deg is None:
            mx = ap.max_valid_angle_deg(
                holo.shape,
                holo.pitch,
                distance_m=self.e.distance_m,
                aperture_deg=aperture_deg,
                v_angle_deg=v_angle_deg,
            )
            h_angles_deg = (0.0,) if mx is None else (-mx, 0.0, mx)
        wins = []
        for th in h_angles_deg:
            win = self.e.window(h_angle_deg=th, v_angle_deg=v_angle_deg, aperture_deg=aperture_deg)
            if win is not None and win.valid:
                wins.append(win)
        n = holo.channels
        for c in range(n):
            if cancel is not None:
                cancel.check()
            plans = [self.plans(win, c, aperture_deg) for win in wins]
            if plans:
                self.tres(c, (plans[-1][0]["N"], plans[-1][1]["N"]))
                cols = (min(w.first_col for w in wins), max(w.last_col for w in wins))
                plan_y = self.plans(wins[0], c, aperture_deg)[0]  # at the grown size
                pc.y_spectrum(self, wins[0], c, plan_y, workers(), cols=cols)
            yield Progress("prepare", c + 1, n, f"{holo.wavelengths[c] * 1e9:g} nm")

    def render(self, win: ap.Window, a_deg: float, check):
        """Generator (``Progress("fft", …)``): the (rows, cols, C) amplitude and its
        (px, py) pitch of the view through window ``win`` with aperture ψ (degrees).

        Parameters
        ----------
        win : Window
            The NRSH aperture window.
        a_deg : float
            ψ, degrees.
        check : callable or None
            The cancel check, called between FFT steps.

        Yields
        ------
        Progress
            "fft" steps; the generator returns (float32 (rows, cols, C) amplitude, (px, py)
            pitch in metres).
        """
        holo = self.e.hologram
        h, w = holo.shape
        n_out_y, n_out_x = self.grid(a_deg)
        pitch = (holo.pitch[0] * w / n_out_x, holo.pitch[1] * h / n_out_y)
        if self.e.distance_m == 0:
            out = yield from self.render_full(win, n_out_y, n_out_x, check)
            return out, pitch
        nch = holo.channels
        jobs = []  # the plans in this thread (they grow g_size in the colours' order)
        for c in range(nch):
            if check:
                check()
            jobs.append((c, self.plans(win, c, a_deg)))
        threads = min(self.e.threads, nch)
        res = np.empty((n_out_y, n_out_x, nch), dtype=np.float32)  # each colour writes its plane
        if threads > 1:  # colours in parallel, their element-wise steps single-threaded

            def run(job):  # T_res is built (when not kept) in the colour's thread
                c, plans = job
                tres = self.tres(c, (plans[0]["N"], plans[1]["N"]))
                return _drive(self.colour(win, c, plans, tres, check=check, nw=1, out=res[:, :, c]))

            for k, _ in enumerate(map_threads(run, jobs, threads)):
                yield Progress("fft", k + 1, nch, f"{holo.wavelengths[k] * 1e9:g} nm perspective")
                if check:  # the other colours may be done already: no view after cancel
                    check()
        else:
            step = 0
            for c, plans in jobs:
                tres = self.tres(c, (plans[0]["N"], plans[1]["N"]))
                gen = self.colour(win, c, plans, tres, check=check, nw=workers(), out=res[:, :, c])
                for label in gen:
                    step += 1
                    yield Progress("fft", step, 3 * nch, label)
        return res, pitch

    def colour(self, win: ap.Window, c: int, plans, tres, *, check, nw, out):
        """Generator (yields step labels, checks ``check`` between FFT steps): the split
        transform of one colour; writes its amplitude on the output grid into ``out``.

        Parameters
        ----------
        win : Window
            The NRSH aperture window.
        c : int
            Colour (channel) index.
        plans : (dict, dict)
            The y and x plans.
        tres : complex64 ndarray
            T_res of this colour.
        check : callable or None
            The cancel check, called between FFT steps.
        nw : int
            Threads of the element-wise steps and FFTs.
        out : float32 ndarray (rows, cols)
            Where the amplitude goes (a plane of the view's (rows, cols, C) array).

        Yields
        ------
        str
            Step labels; the generator returns ``out``.
        """
        lam = self.e.hologram.wavelengths[c]
        plan_y, plan_x = plans
        ys = pc.y_spectrum(self, win, c, plan_y, nw)
        yield f"{lam * 1e9:g} nm aperture spectrum"
        if check:
            check()
        xw = pc.x_chain(self, win, c, plans, tres, ys, nw)
        yield f"{lam * 1e9:g} nm non-paraxial residual, Fresnel x {plan_x['Nb']}"
        if check:
            check()
        inten, spans = pc.y_chain(self, c, plans, xw, nw)
        out[...] = self._amp_from_intensity(pc.resample(lam, plans, inten, spans))
        yield f"{lam * 1e9:g} nm Fresnel {plan_y['Nb']}x{plan_x['Nb']}"
        return out

    def _amp_from_intensity(self, inten: np.ndarray) -> np.ndarray:
        inten = np.maximum(inten, 0, out=inten)
        if self.e.config.save_intensity:
            return inten
        return np.sqrt(inten, out=inten)

    def render_full(self, win: ap.Window, n_out_y: int, n_out_x: int, check):
        """Generator (z = 0): the full ASM of the windowed hologram, intensity binned to
        the output grid; returns the (rows, cols, C) amplitude.

        Parameters
        ----------
        win : Window
            The NRSH aperture window.
        n_out_y : int
            Output rows.
        n_out_x : int
            Output cols.
        check : callable or None
            The cancel check, called between FFT steps.

        Yields
        ------
        Progress
            "fft" steps; the generator returns the float32 (rows, cols, C) amplitude.
        """
        holo, cfg = self.e.hologram, self.e.config
        out = []
        for c, lam in enumerate(holo.wavelengths):
            gen = prop.asm_steps(
                holo.channel(c),
                pitch=holo.pitch,
                wavelength_m=lam,
                distance_m=self.e.distance_m,
                zero_pad=cfg.zero_pad,
                float64_phase=True,
                window=win,
                apod=cfg.apod,
                check=check,
            )
            steps = itertools.count(1)
            u = yield from relay(
                gen, lambda step, steps=steps: Progress("fft", next(steps), 3, str(step))
            )
            inten = (np.abs(u) ** 2).astype(np.float64)
            binned = sm.bin_to_grid(inten, (n_out_y, n_out_x)).astype(np.float32)
            out.append(self._amp_from_intensity(binned))
        return np.stack(out, axis=2)
