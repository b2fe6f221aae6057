"""NRSH's own rendering steps as the CTC workflows use them (docs/ctc.md, "Views").

The CTC views go through the reference engine (NRSH-exact) one at a time, with NRSH's
pixel-mode windows, the first view's clip levels reused, and NRSH's ``real2uint``
quantisation; ``ctc/render.py`` builds its workflow from these.
"""

from __future__ import annotations

from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines import get_engine
from hol2lfd_qt.optics.kernels.aperture import Window
from hol2lfd_qt.optics.kernels.aperture import pixel_window as _pixel_window
from hol2lfd_qt.optics.kernels.postprocess import apply_clip, clip_levels, quantise
from hol2lfd_qt.optics.params import AngleAperture, Aperture, PixelAperture, PixelPosition
from hol2lfd_qt.progress import CancelToken

__all__ = [
    "Window",
    "apply_clip",
    "clip_levels",
    "nrsh_view",
    "pixel_window",
    "quantise",
]


def pixel_window(shape: tuple[int, int], at: PixelPosition, aperture: PixelAperture) -> Window:
    """NRSH's pixel-mode window of ``aperture`` at ``at`` in an array of ``shape``
    (``valid`` False with a reason when it does not fit).

    Parameters
    ----------
    shape : (int, int)
        The hologram's (rows, cols).
    at : PixelPosition
        h, v in [−1, 1].
    aperture : PixelAperture
        The window's rows x cols.

    Returns
    -------
    Window
    """
    return _pixel_window(shape, h_pos=at.h, v_pos=at.v, size_px=aperture.engine_value)


def nrsh_view(
    hologram: Hologram,
    config: NRSHConfig,
    *,
    distance_m: float,
    at: PixelPosition,
    aperture: Aperture,
    window=None,
    cancel: CancelToken | None = None,
):
    """The reference engine's perspective view at ``at`` (a generator of the engine's
    "fft" events; returns the :class:`~hol2lfd_qt.optics.engines.ViewImage`).

    ``aperture`` is a :class:`PixelAperture`, or ``AngleAperture(0)`` for the whole
    hologram; ``window`` the view's window when the caller checked it already
    (:func:`pixel_window`).

    Parameters
    ----------
    hologram : Hologram
        The field.
    config : NRSHConfig
        The CTC config.
    distance_m : float
        Reconstruction distance, metres.
    at : PixelPosition
        The window's position.
    aperture : PixelAperture or AngleAperture
        The window, or ``AngleAperture(0)``.
    window : Window, optional
        The checked window.
    cancel : CancelToken, optional
        Checked between FFT steps.

    Yields
    ------
    Progress
        The engine's "fft" events; the generator returns the ViewImage.
    """
    if isinstance(aperture, AngleAperture) and not aperture.whole:
        raise ValueError("the CTC views use pixel-mode apertures (or the whole hologram)")
    eng = get_engine("reference")(hologram, config, distance_m=distance_m)
    kw = {} if window is None else {"window": window}
    return (
        yield from eng.iter_view_image(
            h_angle_deg=at.h,
            v_angle_deg=at.v,
            aperture_deg=aperture.engine_value,
            view="perspective",
            cancel=cancel,
            **kw,
        )
    )
