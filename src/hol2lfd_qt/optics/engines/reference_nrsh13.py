"""The NRSH 13 steps beyond the BCOM path, wired into the reference engine
(docs/nrsh_port.md part 2 §1): run-level B1 (binary pre-filter) and B2 (on-axis conversion) on the
hologram, 2a (DC filter) on each propagated channel, and 3a–3c (colour alignment, twin
filter, low-resolution resize, squaring) on the view's amplitude.

The steps are chosen by :func:`~hol2lfd_qt.optics.kernels.nrsh13.resolve_steps`;
:func:`steps_for` does it for a hologram, reading its kind (binary or not) and family tag when
the hologram carries them.
"""

from __future__ import annotations

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels import binary as binary_k
from hol2lfd_qt.optics.kernels import lowres, wut
from hol2lfd_qt.optics.kernels.dc_filter import apply_dc_filter, dc_mask
from hol2lfd_qt.optics.kernels.nrsh13 import RunOptions, Steps, resolve_steps


def hologram_kind(hologram) -> str:
    """The hologram's kind: binary, real or complex (holograms without a kind are complex).

    Parameters
    ----------
    hologram : Hologram

    Returns
    -------
    str
    """
    return str(getattr(hologram, "kind", "complex") or "complex")


def steps_for(hologram, config, options: RunOptions | None = None) -> Steps:
    """The NRSH 13 steps of a run on ``hologram`` (its family tag is the default dataset).

    Parameters
    ----------
    hologram : Hologram
    config : NRSHConfig
    options : RunOptions, optional

    Returns
    -------
    Steps
    """
    o = options or RunOptions()
    family = str(getattr(hologram, "family", "") or "")
    if not o.dataset and family:
        from dataclasses import replace

        o = replace(o, dataset=family)
    return resolve_steps(config, o, binary=hologram_kind(hologram) == "binary")


def _raw_field(hologram) -> np.ndarray:
    f = np.asarray(hologram.field)
    if f.dtype == np.bool_:
        return f
    if hologram_kind(hologram) == "binary" and np.iscomplexobj(f):
        return f.real != 0
    return f


def prepare_hologram(hologram, steps: Steps):
    """Steps B1 and B2 on the whole hologram, once per run (a new complex64 hologram).

    B1 (binary): the pre-filter halves the filtered axis, the pitch stays (NRSH's choice).
    B2 (``_on_axis`` tag): the spectrum is shifted right by mround(C/4) columns.

    Parameters
    ----------
    hologram : Hologram
    steps : Steps

    Returns
    -------
    Hologram
        ``hologram`` itself when neither step applies.

    Raises
    ------
    ParameterError
        A binary hologram whose filtered axis is not a multiple of 4 (before any work).
    """
    if not (steps.binary or steps.on_axis):
        if hologram_kind(hologram) != "complex" and hasattr(hologram, "as_complex"):
            return hologram.as_complex()
        return hologram
    f = _raw_field(hologram)
    if steps.binary:
        f = binary_k.prefilter(
            f.astype(bool) if f.dtype != np.bool_ else f,
            offaxisfilter=steps.offaxisfilter,
            reffronorm=steps.reffronorm,
        )
    if steps.on_axis:
        f = wut.on_axis_to_off_axis(f)
    f = np.ascontiguousarray(f, dtype=np.complex64)
    changes = {"kind": "complex"} if hasattr(hologram, "kind") else {}
    return hologram.with_field(f, **changes)


def check_steps(hologram, config, steps: Steps) -> None:
    """NRSH's edge-case errors, one line before any work.

    Binary sizes not a multiple of 4, two pitch values with colour alignment or with the
    EmergImg kernel, odd sizes for the WUT filters.

    Parameters
    ----------
    hologram : Hologram
    config : NRSHConfig
    steps : Steps

    Raises
    ------
    ParameterError
    """
    shape = tuple(np.shape(hologram.field))
    if steps.binary:
        binary_k.check_binary_shape(shape, steps.offaxisfilter)
    # the kernels take the hologram's pitch; NRSH fails on the config's: either two-valued
    px, py = config.pixel_pitch if len(set(config.pixel_pitch)) == 2 else hologram.pitch
    two = px != py
    colours = len(hologram.wavelengths)
    if steps.wut and colours == 3 and two:
        raise ParameterError(
            f"colour alignment (dataset wut_disp) needs one pixel pitch, got ({px:g}, {py:g}) "
            "(NRSH: operator *: nonconformant arguments)",
            field="pixel_pitch",
        )
    if steps.emergimg_fresnel and two:
        raise ParameterError(
            f"the EmergImg Fresnel kernel needs one pixel pitch, got ({px:g}, {py:g}) "
            "(NRSH fails with a size mismatch)",
            field="pixel_pitch",
        )
    if steps.wut:
        _check_wut_sizes(shape, config, steps, colours)
    r = config.ref_wave_rad
    if steps.wut and colours == 3 and not (r is not None and np.isfinite(r) and r != 0):
        raise ParameterError(
            f"colour alignment (dataset wut_disp) divides by the reference wave's radius, "
            f"got {r!r}: give ref_wave_rad in the config (NRSH: ref_wave_rad must be a scalar)",
            field="ref_wave_rad",
        )


def _field_shape(shape: tuple, config, steps: Steps) -> tuple[int, int]:
    """(R, C) of the propagated field: halved by B1, even-cropped by Fourier-Fresnel."""
    r, c = shape[:2]
    if steps.binary:
        r, c = (r, c // 2) if steps.offaxisfilter == "v" else (r // 2, c)
    if config.method == "fourier-fresnel":
        r, c = r - r % 2, c - c % 2
    return r, c


def _check_wut_sizes(shape: tuple, config, steps: Steps, colours: int) -> None:
    """The WUT DC filter and colour alignment on an odd-sized field fail in NRSH."""

    r, c = _field_shape(shape, config, steps)
    dc_mask((r, c), steps.dc_filter_type, steps.dc_filter_size)  # raises for odd sizes
    if colours == 3 and (r % 2 or c % 2):
        raise ParameterError(
            f"colour alignment needs an even-sized field, got {r}x{c} (NRSH: padarray: "
            "PADSIZE must be a vector of non-negative integers)",
            field="shift_yx_r",
        )


class Nrsh13Mixin:
    """Steps 2a and 3a–3c for :class:`~hol2lfd_qt.optics.engines.reference.ReferenceEngine`.

    The engine sets ``self.steps`` (a :class:`Steps` or None), ``self.options`` (its
    :class:`RunOptions`) and ``self.resize_ratio`` (the targetres ratio or None).
    """

    steps: Steps | None = None
    options: RunOptions | None = None
    resize_ratio = None

    @property
    def keeps_colour_grids(self) -> bool:
        """Whether the colours stay on their own Fresnel grids (``wut_disp``): NRSH's colour
        alignment magnifies red and green onto blue's grid itself, so the port's common-grid
        resampling would do it twice."""
        return self.steps is not None and self.steps.wut

    @property
    def defers_square(self) -> bool:
        """Whether |U|² waits for step 3c (NRSH 13 steps are on)."""
        return self.steps is not None

    def after_propagation(self, u: np.ndarray) -> np.ndarray:
        """Step 2a: the DC filter of ``wut_disp`` on one propagated channel.

        Parameters
        ----------
        u : complex ndarray (h, w)

        Returns
        -------
        complex ndarray
            ``u`` itself when the filter is off.
        """
        s = self.steps
        if s is None or not s.wut:
            return u
        return apply_dc_filter(u, s.dc_filter_type, s.dc_filter_size)

    def after_amplitude(self, amp: np.ndarray, pitch, *, distance_m: float, aperture):
        """Steps 3a–3c on the (h, w, C) amplitude; returns (image, pitch).

        Parameters
        ----------
        amp : float ndarray (h, w, C)
        pitch : (float, float)
            The amplitude's sampling.
        distance_m : float
        aperture : float or (int, int)
            The view's aperture (DR's aperture mode needs a pixel aperture).

        Returns
        -------
        (float32 ndarray, (float, float))
        """
        s, cfg = self.steps, self.config
        if s is None:
            return amp, pitch
        a = amp
        if s.wut:
            if a.shape[2] == 3:
                a = wut.colour_align(
                    a,
                    wlen=self.hologram.wavelengths,
                    ref_wave_rad=float(cfg.ref_wave_rad or 0.0),
                    pixel_pitch=self.hologram.pitch[0],
                    shift_yx_r=s.shift_yx_r,
                    shift_yx_g=s.shift_yx_g,
                )
            a = wut.twin_filter(a, s.img_flt)
        a, pitch = self._resize(a, pitch, distance_m, aperture)
        a = np.asarray(a, dtype=np.float32)
        if cfg.save_intensity:
            a = a * a
        return np.ascontiguousarray(a), pitch

    def _resize(self, a, pitch, distance_m, aperture):
        s = self.steps
        mode = s.lowresmode
        if mode == "disable":
            return a, pitch
        h, w = a.shape[:2]
        if mode == "custom":
            out = np.asarray(self.options.resize_fun(a))
            if out.ndim == 2:
                out = out[:, :, None]
        else:
            if mode == "aperture":
                if not isinstance(aperture, tuple | list):
                    raise ParameterError(
                        "resize_fun DR needs a pixel aperture (NRSH switches angle apertures "
                        "to the whole hologram in pixel mode)",
                        field="resize_fun",
                    )
                ratio = lowres.aperture_ratio(
                    wlen=self.hologram.wavelengths,
                    distance_m=distance_m,
                    pixel_pitch=self.hologram.pitch,
                    aperture_px=aperture,
                )
            else:
                ratio = self.resize_ratio
            out = lowres.fourier_resize(a, ratio)
        nh, nw = out.shape[:2]
        return out, (pitch[0] * w / nw, pitch[1] * h / nh)
