"""The reference engine: one view computed exactly as NRSH 13 computes it.

Per view and colour channel (docs/nrsh_port.md): aperture in the hologram plane (NRSH index
rules, Hann with ``apod``) → ASM / Fresnel / Fourier-Fresnel on the whole (zero-padded)
hologram → (NRSH orthographic: spectrum mask) → |U| or |U|². Work that does not depend on
the view is done once per engine and kept:

* transfer functions (module cache in :mod:`propagation`);
* ``nrsh-orthographic``: the spectrum of the propagated, unmasked reconstruction;
* ``orthographic`` (physical, ASM): the padded spectrum of the hologram times the
  transfer function — each view is then one band-limited inverse FFT (pruned).

The results equal the straightforward full-size computation to float rounding (tests).
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np

from hol2lfd_qt.errors import ApertureOutOfBounds, ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines import COMPUTE, EngineBase
from hol2lfd_qt.optics.engines.reference_nrsh13 import (
    Nrsh13Mixin,
    check_steps,
    prepare_hologram,
)
from hol2lfd_qt.optics.engines.reference_ortho import OrthographicMixin
from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.optics.kernels import cache, emergimg
from hol2lfd_qt.optics.kernels import fresnel as fres
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.backend import fft, fft2_copy
from hol2lfd_qt.optics.kernels.postprocess import amplitude
from hol2lfd_qt.progress import Progress, relay

VIEWS = ("perspective", "orthographic", "nrsh-orthographic")


def _blocks(idx: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous [a, b) runs of a sorted-by-construction index array (may wrap once)."""
    if idx.size == 0:
        return []
    runs, start = [], 0
    for i in range(1, idx.size):
        if idx[i] != idx[i - 1] + 1:
            runs.append((int(idx[start]), int(idx[i - 1]) + 1))
            start = i
    runs.append((int(idx[start]), int(idx[-1]) + 1))
    return runs


class ReferenceEngine(Nrsh13Mixin, OrthographicMixin, EngineBase):
    """NRSH-exact views of one hologram at one distance.

    Parameters
    ----------
    hologram : Hologram
        complex64 (H, W, C); its ``pitch`` and ``wavelengths`` are used.
    config : NRSHConfig
        Method, zero padding, apodisation, intensity (clipping happens later, in the sweep).
    distance_m : float
        Reconstruction distance z (NRSH sign convention).
    float64_phase : bool
        ASM phase in float64 instead of NRSH's float32.
    literal : bool
        Compute every ASM view (perspective and orthographic) the way NRSH does, with
        nothing kept or pruned: per view and colour a fresh zero-padded array, a full 2-D
        FFT pair and a newly built transfer function
        (``propagation.asm_steps(..., literal=True)``). The same numbers to
        float rounding, several times slower; the benchmarks' cost baseline.
    steps : Steps, optional
        The NRSH 13 steps beyond the BCOM path
        (:func:`~hol2lfd_qt.optics.engines.reference_nrsh13.steps_for`): the binary
        pre-filter and on-axis conversion are applied to the hologram here, the DC filter
        after each propagation, colour alignment, twin filter, resize and squaring on each
        view's amplitude, the EmergImg kernel for ``fresnel``. None: the BCOM path only.
    options : RunOptions, optional
        The run options (the custom ``resize_fun``).
    resize_ratio : (float, float), optional
        The Fourier-resize ratio of ``targetres`` mode (from
        :func:`~hol2lfd_qt.optics.kernels.lowres.targetres_setup`).
    """

    name = "reference"

    def __init__(
        self,
        hologram: Hologram,
        config: NRSHConfig,
        *,
        distance_m: float,
        float64_phase: bool = False,
        literal: bool = False,
        steps=None,
        options=None,
        resize_ratio=None,
    ):
        self.check_inputs(hologram, config, distance_m)
        self.steps, self.options, self.resize_ratio = steps, options, resize_ratio
        if steps is not None:
            check_steps(hologram, config, steps)
            hologram = prepare_hologram(hologram, steps)
        self.literal = bool(literal)
        self.hologram = hologram
        self.config = config
        self.distance_m = float(distance_m)
        self.float64_phase = bool(float64_phase)
        self._work: np.ndarray | None = None
        self._nrsh_ortho_spec: dict[int, np.ndarray] = {}
        self._ortho_spec: dict[int, np.ndarray] = {}
        if config.method == "fourier-fresnel" and self.distance_m == 0:
            raise ParameterError("Fourier-Fresnel needs a non-zero distance", field="distance_m")

    # -- geometry ---------------------------------------------------------------------
    @property
    def method(self) -> str:
        """The config's propagation method (``asm``, ``fresnel``, ``fourier-fresnel``)."""
        return self.config.method

    def output_pitch(self, shape: tuple[int, int]) -> tuple[float, float]:
        """(px, py) in metres of an (h, w) view image: the hologram pitch for the ASM,
        λ_min|z|/(N p) for Fresnel / Fourier-Fresnel (the grid every colour is resampled
        onto; for a Fourier hologram cropped to an aperture, N is the crop).

        Parameters
        ----------
        shape : (int, int)
            (h, w) of the image.

        Returns
        -------
        (float, float)
            (px, py), metres.
        """
        if self.method == "asm" or self.distance_m == 0:
            return self.hologram.pitch
        return self._pitch_for(min(self.hologram.wavelengths), shape)

    def _pitch_for(self, lam: float, shape: tuple[int, int]) -> tuple[float, float]:
        """Output pitch λ|z|/(N p) (×2 for zero-padded Fresnel) of an (N_y, N_x) result."""
        f = 2.0 if (self.method == "fresnel" and self.config.zero_pad) else 1.0
        px, py = self.hologram.pitch
        return (
            f * lam * abs(self.distance_m) / (shape[1] * px),
            f * lam * abs(self.distance_m) / (shape[0] * py),
        )

    def steps_per_view(self, view: str = "perspective") -> int:
        """FFT steps (progress events) of one view of ``view``.

        Parameters
        ----------
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".

        Returns
        -------
        int
            Steps over all colours.
        """
        per = {"asm": 3, "fresnel": 1, "fourier-fresnel": 1}[self.method]
        if view == "nrsh-orthographic":
            per += 1
        if view == "orthographic" and not (self.literal and self.method == "asm"):
            per = 1
        return per * self.hologram.channels

    # -- memory -----------------------------------------------------------------------
    def memory_needed(self, view: str = "perspective") -> int:
        """Bytes a view of ``view`` needs beyond the hologram (an upper estimate).

        ASM: the zero-padded work array and the transfer function (both padded-size
        complex64), three hologram-size complex64 arrays (the colour's field, its windowed
        copy, the cropped result) and the float32 (H, W, C) image; the physical
        orthographic view keeps one padded spectrum per colour besides;
        ``nrsh-orthographic`` adds the kept centred spectra; Fresnel methods three padded
        arrays. tests/optics/test_memory.py checks it against traced allocations.

        Parameters
        ----------
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".

        Returns
        -------
        int
            Bytes.
        """
        h, w = self.hologram.shape
        nch = self.hologram.channels
        padded = int(np.prod(prop.asm_padded_shape((h, w), self.config.zero_pad))) * 8
        image, field = h * w * nch * 4, h * w * 8
        if self.method != "asm":
            return 3 * padded + 3 * field + image
        if view == "orthographic" and not self.literal:
            return (nch + 1) * padded + padded // 2 + 2 * field + image
        if view == "nrsh-orthographic":
            return 2 * padded + (nch + 2) * field + image
        return 2 * padded + 3 * field + image

    def _held_bytes(self) -> int:
        arrays = [self._work, *self._nrsh_ortho_spec.values(), *self._ortho_spec.values()]
        return sum(a.nbytes for a in arrays if a is not None)

    def check_memory(self, view: str = "perspective") -> None:
        """Refuse, before any work, a view whose arrays do not fit in the memory available.

        Parameters
        ----------
        view : str
            The view model.

        Raises
        ------
        ParameterError
            (field "engine") naming the memory the view needs and what is available.
        """

        need = self.memory_needed(view) - self._held_bytes()
        avail = cache.available_bytes()
        if need > avail:
            h, w = self.hologram.shape
            raise ParameterError(
                f"the reference engine needs {self.memory_needed(view) / 2**30:.1f} GiB for "
                f"a {view} view of this {h}x{w}x{self.hologram.channels} hologram "
                f"(zero-padded {'on' if self.config.zero_pad else 'off'}), "
                f"{avail / 2**30:.1f} GiB are available; use the fast engine",
                field="engine",
            )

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
        """Generator: yields ``Progress("fft", …)`` after each FFT step (``cancel`` is
        checked between steps) and returns the :class:`~hol2lfd_qt.optics.engines.ViewImage`.

        Parameters
        ----------
        h_angle_deg, v_angle_deg : float
            View angles θ, φ, degrees.
        aperture_deg : float or (int, int)
            ψ in degrees, or NRSH's pixel-mode window size.
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".
        cancel : CancelToken or None
        window : Window or None, optional
            The view's window as the caller computed and checked it (default: computed
            here, :meth:`window`).

        Raises
        ------
        ApertureOutOfBounds
            When the aperture does not fit (before any FFT).
        ParameterError
            For a bad view, or (field "engine", before any work) when the view's arrays
            do not fit in the memory available (:meth:`check_memory`).
        Cancelled
            ``cancel`` was set.

        Returns
        -------
        ViewImage
            The view with its sampling (the generator's return value).
        """
        amp = yield from self._amplitude(
            h_angle_deg, v_angle_deg, aperture_deg, view, cancel, window
        )
        amp, pitch = self.after_amplitude(
            amp,
            self.output_pitch(amp.shape[:2]),
            distance_m=self.distance_m,
            aperture=aperture_deg,
        )
        return self.result(
            amp,
            pitch,
            h=h_angle_deg,
            v=v_angle_deg,
            a=aperture_deg,
            view=view,
            method=self.method,
        )

    def _amplitude(self, h_angle_deg, v_angle_deg, aperture_deg, view, cancel, window=COMPUTE):
        """Generator behind :meth:`iter_view_image`: the (h, w, C) amplitude."""
        check = self.begin_view(view, VIEWS, cancel)
        self.check_memory(view)
        holo = self.hologram
        nch = holo.channels
        total = self.steps_per_view(view)
        if view == "orthographic":
            gen = self._orthographic(h_angle_deg, v_angle_deg, float(aperture_deg), check)
            return (yield from self._wrap(gen, total))
        win = window
        if window is COMPUTE:
            win = self.window(
                h_angle_deg=h_angle_deg,
                v_angle_deg=v_angle_deg,
                aperture_deg=aperture_deg,
                view=view,
            )
        if win is not None and not win.valid:
            raise ApertureOutOfBounds(
                f"view at h={h_angle_deg:g}°, v={v_angle_deg:g}° (aperture "
                f"{aperture_deg}) does not fit in the hologram: {win.reason}",
                views=[(0, win.reason)],
            )
        if win is not None and win.warning:
            warnings.warn(
                f"view at h={h_angle_deg:g}°, v={v_angle_deg:g}°: {win.warning} "
                "(NRSH warns and goes on)",
                UserWarning,
                stacklevel=2,
            )
        channels = []
        out = None
        if self.method == "asm":  # amplitudes straight into the (H, W, C) result
            out = np.empty((*holo.shape, nch), dtype=np.float32)
        done = itertools.count(1)
        for c in range(nch):
            if view == "nrsh-orthographic":
                gen = self._nrsh_orthographic_channel(c, win, check)
            else:
                gen = self._propagate_channel(c, win, check)
            nm = f"{holo.wavelengths[c] * 1e9:g} nm"
            u = yield from relay(
                gen,
                lambda step, nm=nm: Progress("fft", min(next(done), total), total, f"{nm} {step}"),
            )
            if view != "nrsh-orthographic":  # there it comes before the spectrum mask
                u = self.after_propagation(u)
            square = self.config.save_intensity and not self.defers_square
            if out is not None:
                dst = out[:, :, c]
                np.abs(u, out=dst)
                if square:
                    np.multiply(dst, dst, out=dst)
                continue
            a = amplitude(u, intensity=square)
            channels.append(a if self.keeps_colour_grids else self._to_common_grid(c, a))
        return out if out is not None else np.stack(channels, axis=2)

    def _wrap(self, gen, total):
        done = itertools.count(1)
        return (
            yield from relay(gen, lambda step: Progress("fft", min(next(done), total), total, step))
        )

    def _to_common_grid(self, c: int, a: np.ndarray) -> np.ndarray:
        if self.method == "asm" or self.distance_m == 0:
            return a
        src = self._pitch_for(self.hologram.wavelengths[c], a.shape)
        dst = self._pitch_for(min(self.hologram.wavelengths), a.shape)
        if np.allclose(src, dst, rtol=1e-12, atol=0):
            return a
        return prop.resample_amplitude(a, from_pitch=src, to_pitch=dst, shape=a.shape)

    def _propagate_channel(self, c: int, win: ap.Window | None, check):
        """Generator: aperture + propagation of channel ``c``; returns complex64 U."""
        holo, cfg = self.hologram, self.config
        f = holo.channel(c)
        lam = holo.wavelengths[c]
        z = self.distance_m
        if cfg.method == "asm" and self.literal:
            return (
                yield from prop.asm_steps(
                    f,
                    pitch=holo.pitch,
                    wavelength_m=lam,
                    distance_m=z,
                    zero_pad=cfg.zero_pad,
                    float64_phase=self.float64_phase,
                    window=win,
                    apod=cfg.apod,
                    check=check,
                    literal=True,
                )
            )
        if cfg.method == "asm":
            shape = prop.asm_padded_shape(holo.shape, cfg.zero_pad)
            if self._work is None or self._work.shape != shape:
                self._work = None
                self._work = np.zeros(shape, dtype=np.complex64)
            return (
                yield from prop.asm_steps(
                    f,
                    pitch=holo.pitch,
                    wavelength_m=lam,
                    distance_m=z,
                    zero_pad=cfg.zero_pad,
                    float64_phase=self.float64_phase,
                    window=win,
                    apod=cfg.apod,
                    check=check,
                    work=self._work,
                    copy=False,
                )
            )
        if cfg.method == "fresnel" and self.steps is not None and self.steps.emergimg_fresnel:
            masked = ap.apply_window(f, win, apod=cfg.apod)
            u = emergimg.emergimg_fresnel(
                masked,
                pixel_pitch=holo.pitch[0],
                wavelength_m=lam,
                distance_m=z,
                zero_pad=cfg.zero_pad,
            )
            yield "fresnel"
            return u.astype(np.complex64)
        if cfg.method == "fresnel":
            masked = ap.apply_window(f, win, apod=cfg.apod)
            u = fres.fresnel(
                masked, pitch=holo.pitch, wavelength_m=lam, distance_m=z, zero_pad=cfg.zero_pad
            )
            yield "fresnel"
            return u
        # Fourier holograms are cropped to the window instead of masked
        if win is not None:
            rs, cs = win.slices
            f = f[rs, cs]
            if cfg.apod:
                f = f * ap.hann2d(win.rows, win.cols)
        u = fres.fourier_fresnel(
            f,
            pitch=holo.pitch,
            wavelength_m=lam,
            distance_m=z,
            ref_wave_rad=float(cfg.ref_wave_rad),
        )
        yield "fourier-fresnel"
        return u

    # -- NRSH's orthographic option ---------------------------------------------------
    def _nrsh_orthographic_channel(self, c: int, win: ap.Window | None, check):
        """NRSH: propagate the whole hologram, centred spectrum, same index rules on it,
        back. For even sizes the shifts fold into index arithmetic:
        ifftshift(ifft2(fftshift(m·fftshift(fft2(ifftshift(U)))))) = ifft2(m'·fft2(U)),
        m' being m moved to FFT order."""
        spec = self._nrsh_ortho_spec.get(c)
        if spec is None:
            u = yield from self._propagate_channel(c, None, check)
            u = self.after_propagation(u)
            if check:
                check()
            if u.shape[0] % 2 or u.shape[1] % 2:  # odd sizes: NRSH's shifts, literally
                spec = np.fft.fftshift(fft2_copy(np.fft.ifftshift(u)))
            else:
                spec = fft2_copy(u)
            spec.setflags(write=False)
            self._nrsh_ortho_spec[c] = spec
        else:
            for _ in range(self.steps_per_view("perspective") // self.hologram.channels):
                yield "cached"
        if check:
            check()
        h, w = spec.shape
        odd = bool(h % 2 or w % 2)
        if win is None:
            out = (
                np.fft.ifftshift(fft2_copy(np.fft.fftshift(spec), inverse=True))
                if odd
                else fft2_copy(spec, inverse=True)
            )
            yield "orthographic"
            return out
        if odd:  # spec is the centred spectrum here
            m = np.zeros_like(spec)
            rs, cl = win.slices
            m[rs, cl] = spec[rs, cl] * (ap.hann2d(win.rows, win.cols) if self.config.apod else 1)
            out = np.fft.ifftshift(fft2_copy(np.fft.fftshift(m), inverse=True))
            yield "orthographic"
            return out
        rows = prop.spectrum_bins(h, win.first_row, win.last_row)
        cols = prop.spectrum_bins(w, win.first_col, win.last_col)
        work = np.zeros((h, w), dtype=np.complex64)
        sub = spec[np.ix_(rows, cols)]
        if self.config.apod:
            sub = sub * ap.hann2d(win.rows, win.cols)
        work[np.ix_(rows, cols)] = sub
        for a, b in _blocks(rows):  # only the window rows are non-zero
            fft(work[a:b], (1,), inverse=True)
        fft(work, (0,), inverse=True)
        yield "orthographic"
        return work
