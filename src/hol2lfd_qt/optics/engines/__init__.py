"""The engines: the protocol shared by the reference (NRSH-exact) and fast engines.

An engine is built once per (hologram, config, distance) and then renders views::

    eng = get_engine("reference")(hologram, config, distance_m=1.7e-3)
    v = eng.view_image(h_angle_deg=5, v_angle_deg=0, aperture_deg=6, view="perspective")
    v.image          # float32 (h, w, C): |U| (|U|² with save_intensity) before clipping
    v.pitch_m        # (px, py) of that image, metres
    v.extent_m       # (left, right, bottom, top) of the region it covers, metres

The image travels with its sampling (:class:`ViewImage`); an engine keeps no "pitch of
the last call". Row 0 is at the top and x to the right; every engine covers the same
region of the reconstruction plane as the reference engine (a fast engine on fewer
pixels). docs/nrsh_port.md describes the reference method, docs/fast_engine.md the fast
one.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.progress import drive

#: ``iter_view_image(window=COMPUTE)``: the engine computes the view's window itself;
#: callers that checked the view already (``optics.sweep``) hand their window in.
COMPUTE = object()

#: Engine name → (module, class).
ENGINE_CLASSES = {
    "reference": ("hol2lfd_qt.optics.engines.reference", "ReferenceEngine"),
    "fast": ("hol2lfd_qt.optics.engines.fast", "FastEngine"),
}


@dataclass(frozen=True, eq=False)
class ViewImage:
    """One rendered view with its sampling.

    Attributes
    ----------
    image : float32 ndarray (h, w, C)
        |U| (|U|² with ``save_intensity``) before clipping, row 0 at the top.
    pitch_m : (float, float)
        (px, py) sample spacing of ``image``, metres.
    h_angle_deg, v_angle_deg : float
        The view's angles θ and φ, degrees.
    aperture_deg : float or (int, int)
        ψ in degrees (or NRSH's pixel-mode aperture).
    view : str
        The view model ("perspective", "orthographic", "nrsh-orthographic").
    method : str
        How it was computed (e.g. "asm", "orthographic-subband", "perspective-split").
    """

    image: np.ndarray
    pitch_m: tuple[float, float]
    h_angle_deg: float
    v_angle_deg: float
    aperture_deg: float | tuple
    view: str
    method: str = ""

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) of the covered region, metres, centred on the
        hologram's centre (matplotlib's ``extent`` order)."""
        h, w = self.image.shape[:2]
        hx, hy = 0.5 * w * self.pitch_m[0], 0.5 * h * self.pitch_m[1]
        return (-hx, hx, -hy, hy)


@runtime_checkable
class Engine(Protocol):
    """What every engine provides (constructed as ``Cls(hologram, config, *, distance_m,
    float64_phase=False)``)."""

    def iter_view_image(
        self, *, h_angle_deg: float, v_angle_deg: float, aperture_deg, view: str, cancel=None
    ):
        """Generator: yields ``Progress("fft", …)`` between FFT steps, returns a
        :class:`ViewImage`.

        Parameters
        ----------
        h_angle_deg : float
            θ, horizontal view angle, degrees.
        v_angle_deg : float
            φ, vertical view angle, degrees.
        aperture_deg : float or (int, int)
            ψ, the aperture half-angle in degrees (0: whole hologram), or NRSH's pixel-mode
            window size.
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".
        cancel : CancelToken or None
            Checked between FFT steps.

        Returns
        -------
        ViewImage
            The view with its sampling (the generator's return value).
        """
        ...

    def view_image(
        self, *, h_angle_deg: float, v_angle_deg: float, aperture_deg, view: str, cancel=None
    ) -> ViewImage:
        """The view with its sampling.

        Parameters
        ----------
        h_angle_deg : float
            θ, horizontal view angle, degrees.
        v_angle_deg : float
            φ, vertical view angle, degrees.
        aperture_deg : float or (int, int)
            ψ, the aperture half-angle in degrees (0: whole hologram), or NRSH's pixel-mode
            window size.
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".
        cancel : CancelToken or None
            Checked between FFT steps.

        Returns
        -------
        ViewImage
            Image, pitch, extent, angles and view model.
        """
        ...


class EngineBase:
    """Shared by the engines: input checks, the start of every view, and the driven
    forms :meth:`view_image` / :meth:`view_amplitude` of the generator
    ``iter_view_image`` each engine implements."""

    @staticmethod
    def check_inputs(hologram, config, distance_m: float) -> None:
        """The checks every engine makes before any work.

        Parameters
        ----------
        hologram : Hologram
            The complex field (H, W, C) with its pitch and wavelengths.
        config : NRSHConfig
            The reconstruction settings.
        distance_m : float
            Reconstruction distance z, metres.

        Raises
        ------
        ParameterError
            (field "distance_m") for a non-finite distance; (field "wlen") when the config
            does not give one wavelength per hologram channel.
        """
        if not math.isfinite(float(distance_m)):
            raise ParameterError(
                f"must be a finite number of metres, got {distance_m}", field="distance_m"
            )
        if len(config.wlen) != hologram.channels:
            raise ParameterError(
                f"config {config.name!r} has {len(config.wlen)} wavelength(s) "
                f"but the hologram has {hologram.channels} channel(s)",
                field="wlen",
            )

    @staticmethod
    def begin_view(view: str, views, cancel):
        """Start of every ``iter_view_image``: checks ``view`` and ``cancel`` once.

        Parameters
        ----------
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".
        views : sequence of str
            The view models the engine renders.
        cancel : CancelToken or None
            Checked between FFT steps.

        Returns
        -------
        callable or None
            The cancel check to call between FFT steps.

        Raises
        ------
        ParameterError
            (field "view") when ``view`` is not one of ``views``.
        Cancelled
            When ``cancel`` is set already.
        """
        if view not in views:
            raise ParameterError(f"expected one of {', '.join(views)}, got {view!r}", field="view")
        check = cancel.check if cancel is not None else None
        if check:
            check()
        return check

    @staticmethod
    def result(image, pitch_m, *, h, v, a, view: str, method: str) -> ViewImage:
        """A :class:`ViewImage` of float32 ``image`` sampled at ``pitch_m``.

        Parameters
        ----------
        image : float32 ndarray (h, w, C)
            The amplitude before clipping.
        pitch_m : (float, float)
            (px, py) of the image, metres.
        h : float
            θ, degrees.
        v : float
            φ, degrees.
        a : float or (int, int)
            ψ, degrees, or the pixel window.
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".
        method : str
            The propagation method.

        Returns
        -------
        ViewImage
            The image with its sampling.
        """
        return ViewImage(
            np.asarray(image, dtype=np.float32),
            (float(pitch_m[0]), float(pitch_m[1])),
            float(h),
            float(v),
            a,
            view,
            method,
        )

    def forget_history(self) -> None:
        """Make the next views exactly what a freshly made engine gives for them (an
        engine whose views depend on what it computed before overrides this; the others
        have nothing to forget)."""

    def window(
        self, *, h_angle_deg: float, v_angle_deg: float, aperture_deg, view: str = "perspective"
    ) -> ap.Window | None:
        """The NRSH aperture window of a view (``None``: no aperture, or the physical
        orthographic model, which selects directions instead).

        Parameters
        ----------
        h_angle_deg : float
            θ, horizontal view angle, degrees (pixel mode: the position h in [−1, 1]).
        v_angle_deg : float
            φ, vertical view angle, degrees (pixel mode: the position v in [−1, 1]).
        aperture_deg : float or (int, int)
            ψ, the aperture half-angle in degrees (0: whole hologram), or NRSH's pixel-mode
            window size.
        view : str
            "perspective", "orthographic" or "nrsh-orthographic".

        Returns
        -------
        Window or None
            The window.
        """
        if view == "orthographic":
            return None
        return ap.aperture_window(
            self.hologram.shape,
            self.hologram.pitch,
            distance_m=self.distance_m,
            h_angle_deg=h_angle_deg,
            v_angle_deg=v_angle_deg,
            aperture_deg=aperture_deg,
        )

    def view_image(
        self,
        *,
        h_angle_deg: float = 0.0,
        v_angle_deg: float = 0.0,
        aperture_deg=0.0,
        view: str = "perspective",
        cancel=None,
    ) -> ViewImage:
        """One view with its sampling (``iter_view_image`` driven to the end).

        Parameters
        ----------
        h_angle_deg, v_angle_deg : float
            View angles θ, φ, degrees.
        aperture_deg : float or (int, int)
            ψ, degrees (the reference engine also takes NRSH's pixel mode).
        view : str
            View model.
        cancel : CancelToken or None
            Checked between FFT steps.

        Returns
        -------
        ViewImage

        Raises
        ------
        ApertureOutOfBounds, ParameterError, Cancelled
        """

        return drive(
            self.iter_view_image(
                h_angle_deg=h_angle_deg,
                v_angle_deg=v_angle_deg,
                aperture_deg=aperture_deg,
                view=view,
                cancel=cancel,
            )
        )

    def view_amplitude(self, **kw) -> np.ndarray:
        """``view_image(**kw).image``: float32 (h, w, C) before clipping.

        Parameters
        ----------
        **kw : keyword arguments
            Those of view_image.

        Returns
        -------
        float32 ndarray (h, w, C)
            The amplitude before clipping.
        """
        return self.view_image(**kw).image


def get_engine(name: str) -> type:
    """The engine class for ``name``, imported lazily.

    Parameters
    ----------
    name : str
        "reference" or "fast".

    Returns
    -------
    type
        The engine class.

    Raises
    ------
    ParameterError
        (field "engine") for an unknown name.
    """
    if name not in ENGINE_CLASSES:
        raise ParameterError(
            f"unknown engine {name!r}, expected one of {', '.join(ENGINE_CLASSES)}", field="engine"
        )
    mod_name, cls_name = ENGINE_CLASSES[name]
    return getattr(importlib.import_module(mod_name), cls_name)
