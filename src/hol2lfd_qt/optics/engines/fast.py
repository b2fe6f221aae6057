"""The fast engine: the reference engine's pictures at tile resolution, far less work.

Same protocol as :class:`~hol2lfd_qt.optics.engines.reference.ReferenceEngine` (see
:mod:`hol2lfd_qt.optics.engines`): ``FastEngine(hologram, config, *, distance_m)`` then
``view_image(h_angle_deg=…, v_angle_deg=…, aperture_deg=…, view=…)`` returns a
:class:`~hol2lfd_qt.optics.engines.ViewImage`: float32 (h, w, C) |U| (|U|² with
``save_intensity``) before clipping, covering exactly the reference image's region (the
hologram area) on a coarser grid, with its pitch. The transfer function's phase is
always float64. This module is the facade; the methods are in
:mod:`~hol2lfd_qt.optics.engines.orthographic` (exact) and
:mod:`~hol2lfd_qt.optics.engines.perspective` (exact factorisation, approximate only in
sampling). docs/fast_engine.md gives both methods and their measured error.

Every kept array (spectra, column passes, residual transfer functions, work arrays)
lives in one :class:`~hol2lfd_qt.optics.kernels.cache.ByteCache` per engine
(``engine.cache``), bounded in bytes. Non-ASM methods (Fresnel, Fourier-Fresnel) are
delegated to the reference engine.
"""

from __future__ import annotations

import math

from hol2lfd_qt.errors import ApertureOutOfBounds, ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines import COMPUTE, EngineBase
from hol2lfd_qt.optics.engines.orthographic import OrthographicViews
from hol2lfd_qt.optics.engines.perspective import PerspectiveViews, residual_transfer
from hol2lfd_qt.optics.engines.reference import ReferenceEngine
from hol2lfd_qt.optics.engines.sampling import bin_to_grid
from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.backend import workers
from hol2lfd_qt.optics.kernels.backend import workers as _all_workers
from hol2lfd_qt.optics.kernels.cache import ByteCache, engine_budget
from hol2lfd_qt.progress import Progress

VIEWS = ("perspective", "orthographic")
#: Output samples per band width when none is given. Orthographic views are exact and
#: alias-free at 2. Perspective views use 1.5: on the dices4k-size benchmark the tile-grid
#: NCC against the reference is 0.998 (0.9993 at 2), spot positions and widths unchanged,
#: at 0.6× the time (docs/fast_engine.md); ``oversample=2`` gives the alias-free grid.
DEFAULT_OVERSAMPLE = {"orthographic": 2.0, "perspective": 1.5}

__all__ = ["DEFAULT_OVERSAMPLE", "FastEngine", "bin_to_grid", "residual_transfer"]


class FastEngine(EngineBase):
    """Fast views of one hologram at one distance (see the module docstring).

    Parameters
    ----------
    hologram : Hologram
        complex64 (H, W, C).
    config : NRSHConfig
        Method (ASM for the fast paths), zero padding, apodisation, intensity.
    distance_m : float
        Reconstruction distance z, metres (NRSH sign convention).
    float64_phase : bool
        Accepted for the engine protocol; the fast engine always uses a float64 phase.
    oversample : float or None
        Output samples per band width for both view models (≥ 2 gives alias-free
        intensity). ``None``: :data:`DEFAULT_OVERSAMPLE` per view model.
    cache_bytes : int or None
        Byte budget of the engine's kept arrays (default
        :func:`~hol2lfd_qt.optics.kernels.cache.engine_budget`).

    Raises
    ------
    ParameterError
        For a non-finite distance, a config whose wavelengths do not match the hologram,
        or an oversample below 1.
    """

    name = "fast"

    def __init__(
        self,
        hologram: Hologram,
        config: NRSHConfig,
        *,
        distance_m: float,
        float64_phase: bool = False,
        oversample: float | None = None,
        cache_bytes: int | None = None,
    ):
        self.check_inputs(hologram, config, distance_m)
        if oversample is not None and not (math.isfinite(oversample) and oversample >= 1):
            raise ParameterError(f"expected a number >= 1, got {oversample}", field="oversample")
        self.hologram = hologram
        self.config = config
        self.distance_m = float(distance_m)
        self.float64_phase = True
        self.oversample = None if oversample is None else float(oversample)
        self.cache = ByteCache(
            "fast engine", engine_budget() if cache_bytes is None else cache_bytes
        )
        #: colours computed in parallel threads in perspective views (1: sequential)
        self.threads = hologram.channels if workers() > 1 else 1
        self.ortho = OrthographicViews(self)
        self.persp = PerspectiveViews(self)
        self._reference = None

    # -- geometry ---------------------------------------------------------------------
    def oversample_for(self, view: str) -> float:
        """Output samples per band width used for ``view``.

        Parameters
        ----------
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".

        Returns
        -------
        float
            Samples per band width.
        """
        return self.oversample if self.oversample is not None else DEFAULT_OVERSAMPLE[view]

    @property
    def padded_shape(self) -> tuple[int, int]:
        """(Ny, Nx) of the zero-padded grid (the hologram's with ``zero_pad`` off)."""
        return prop.asm_padded_shape(self.hologram.shape, self.config.zero_pad)

    def orthographic_grid(self, aperture_deg: float) -> tuple[int, int]:
        """(My, Mx): the orthographic sub-band array over the padded period for ψ (deg).

        Parameters
        ----------
        aperture_deg : float
            ψ, degrees.

        Returns
        -------
        (int, int)
            (My, Mx).
        """
        return self.ortho.grid(aperture_deg)

    def perspective_grid(self, aperture_deg: float) -> tuple[int, int]:
        """(rows, cols) of the perspective output grid for ψ (degrees).

        Parameters
        ----------
        aperture_deg : float
            ψ, degrees.

        Returns
        -------
        (int, int)
            (rows, cols).
        """
        return self.persp.grid(aperture_deg)

    # -- one-time preparation -----------------------------------------------------------
    def prepare(self, *, aperture_deg: float | None = None, v_angle_deg: float = 0.0, cancel=None):
        """Generator: the one-time work of orthographic views, per colour.

        With an aperture ψ (degrees): the padded columns' y-transform and the column pass
        shared by the views at ``v_angle_deg``. Without one (``None`` or 0): the padded
        spectrum times the transfer function (ψ = 0 views). Yields ``Progress("prepare",
        c, C)``; anything not prepared is done on first use.

        Parameters
        ----------
        aperture_deg : float or None
            ψ, degrees.
        v_angle_deg : float
            φ, vertical view angle, degrees.
        cancel : CancelToken or None
            Checked between FFT steps.

        Yields
        ------
        Progress
            "prepare" per colour.
        """

        holo = self.hologram
        n = holo.channels
        for c in range(n):
            if cancel is not None:
                cancel.check()
            if aperture_deg:
                a = float(aperture_deg)
                (my, _), (ky, _), start, _ = self.ortho.layout(a)
                self.ortho.column_pass(
                    c,
                    v_angle_deg=v_angle_deg,
                    aperture_deg=a,
                    my=my,
                    start=start,
                    keep_y=ky,
                    nw=workers(),
                )
            else:
                self.ortho.spectrum(c)
            yield Progress("prepare", c + 1, n, f"{holo.wavelengths[c] * 1e9:g} nm")

    def prepare_perspective(
        self, *, aperture_deg: float, h_angles_deg=None, v_angle_deg: float = 0.0, cancel=None
    ):
        """Generator: size the perspective work arrays for the views at ``h_angles_deg``
        (default: the largest angles that fit, both ways) and build their residual
        transfer functions, so that later perspective views only do per-view work.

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
        return (
            yield from self.persp.prepare(
                aperture_deg=aperture_deg,
                h_angles_deg=h_angles_deg,
                v_angle_deg=v_angle_deg,
                cancel=cancel,
            )
        )

    def forget_history(self) -> None:
        """Make the next views exactly what a freshly made engine gives for them.

        The perspective work arrays only grow within an engine (to the widest window
        computed so far), and a view computed on a larger grid differs from a fresh
        engine's by up to ~1 % in amplitude; this sizes them again from the next views.
        The kept arrays stay: each is a pure function of its cache key (T_res per colour
        and grid, the y spectrum per colour, window rows and grid), so a later view whose
        plan asks for the same key gets the bytes a fresh engine would compute. The
        orthographic views have no history (their preparation is kept per ψ and φ).
        """
        self.persp.g_size.clear()

    @property
    def prepared(self) -> bool:
        """Whether every colour's kept spectrum or y-spectrum exists."""
        n = self.hologram.channels
        keys = self.cache.keys()
        return any(sum(1 for k in keys if k[0] == kind) == n for kind in ("spec", "yspec"))

    # -- rendering --------------------------------------------------------------------
    def iter_view_image(
        self,
        *,
        h_angle_deg: float = 0.0,
        v_angle_deg: float = 0.0,
        aperture_deg=0.0,
        view: str = "perspective",
        cancel=None,
        window=COMPUTE,
    ):
        """Generator: yields ``Progress("fft", …)`` between FFT steps (``cancel`` is
        checked there) and returns the :class:`~hol2lfd_qt.optics.engines.ViewImage`.

        Parameters
        ----------
        h_angle_deg, v_angle_deg : float
            θ and φ, degrees.
        aperture_deg : float
            ψ, degrees (pixel-mode apertures are refused).
        view : str
            "perspective" or "orthographic".
        cancel : CancelToken or None
        window : Window or None, optional
            The view's window as the caller computed and checked it (default: computed
            here, :meth:`window`).

        Raises
        ------
        ParameterError
            For ``nrsh-orthographic`` (reference engine only), pixel-mode apertures or an
            unknown view.
        ApertureOutOfBounds
            When the view does not fit (before any FFT).
        Cancelled

        Returns
        -------
        ViewImage
            The view with its sampling (the generator's return value).
        """
        if view == "nrsh-orthographic":
            raise ParameterError(
                "nrsh-orthographic exists for parity with NRSH and needs the "
                "reference engine (--engine reference)",
                field="view",
            )
        check = self.begin_view(view, VIEWS, cancel)
        kw = {"h": h_angle_deg, "v": v_angle_deg, "a": aperture_deg, "view": view}
        if self.config.method != "asm":
            return (
                yield from self._reference_engine().iter_view_image(
                    h_angle_deg=h_angle_deg,
                    v_angle_deg=v_angle_deg,
                    aperture_deg=aperture_deg,
                    view=view,
                    cancel=cancel,
                    window=window,
                )
            )
        if ap.is_pixel_aperture(aperture_deg):
            raise ParameterError(
                "the fast engine takes an aperture angle in degrees, not a pixel-mode aperture",
                field="aperture_deg",
            )
        a = float(aperture_deg)
        if view == "orthographic":
            self._check_band(h_angle_deg, v_angle_deg, a)
            if a == 0:
                amp, pitch = yield from self.ortho.render_full(check)
                return self.result(amp, pitch, method="full", **kw)
            amp, pitch = yield from self.ortho.render(h_angle_deg, v_angle_deg, a, check)
            return self.result(amp, pitch, method="orthographic-subband", **kw)
        if window is COMPUTE:
            window = self.window(h_angle_deg=h_angle_deg, v_angle_deg=v_angle_deg, aperture_deg=a)
        return (yield from self._perspective(window, a, check, kw))

    def _perspective(self, win, a: float, check, kw: dict):
        """Generator: a perspective view through its window (the whole band without)."""
        if win is None:
            amp, pitch = yield from self.ortho.render_full(check)
            return self.result(amp, pitch, method="full", **kw)
        if not win.valid:
            raise ApertureOutOfBounds(
                f"view at h={kw['h']:g}°, v={kw['v']:g}° (aperture {a:g}°) does not "
                f"fit in the hologram: {win.reason}",
                views=[(0, win.reason)],
            )
        amp, pitch = yield from self.persp.render(win, a, check)
        return self.result(amp, pitch, method="perspective-split", **kw)

    def _check_band(self, h_deg: float, v_deg: float, a_deg: float) -> None:
        """ApertureOutOfBounds when an orthographic band leaves the sampled spectrum."""
        if a_deg <= 0:
            return
        reason = ap.orthographic_reason(
            self.hologram.pitch,
            self.hologram.wavelengths,
            h_angle_deg=h_deg,
            v_angle_deg=v_deg,
            aperture_deg=a_deg,
        )
        if reason:
            raise ApertureOutOfBounds(
                f"orthographic view at h={h_deg:g}°, v={v_deg:g}°: {reason}",
                views=[(0, reason)],
            )

    def _reference_engine(self):
        if self._reference is None:
            self._reference = ReferenceEngine(
                self.hologram, self.config, distance_m=self.distance_m, float64_phase=True
            )
        return self._reference

    def orthographic_samples(
        self,
        c: int,
        *,
        h_angle_deg: float,
        v_angle_deg: float,
        aperture_deg: float,
        size: tuple[int, int],
        start: tuple[float, float],
        keep: tuple[int, int] | None = None,
        workers: int | None = None,
    ):
        """Complex field of the orthographic view of colour ``c`` at fine positions.

        Sample (l, m) is the full-size (padded) reconstruction evaluated at hologram row
        ``start[0] + l·Ny/size[0]``, column ``start[1] + m·Nx/size[1]`` (0-based hologram
        indices, Ny × Nx the padded grid), up to a phase; the whole padded period
        (``size`` samples), or its first ``keep`` (rows, cols) only.

        Parameters
        ----------
        c : int
            Colour (channel) index.
        h_angle_deg : float
            θ, horizontal view angle, degrees.
        v_angle_deg : float
            φ, vertical view angle, degrees.
        aperture_deg : float
            ψ, degrees.
        size : (int, int)
            Samples over the padded period.
        start : (float, float)
            Hologram (row, col) of sample (0, 0).
        keep : (int, int) or None
            The first rows and cols kept.
        workers : int or None
            Threads.

        Returns
        -------
        complex64 ndarray (rows, cols)
        """
        nw = workers or _all_workers()
        band = self.ortho.band(c, h_angle_deg, v_angle_deg, aperture_deg, size, start, keep, nw)
        return self.ortho.rows(c, band, 0, band[0].keep_y, nw, slot="all").copy()
