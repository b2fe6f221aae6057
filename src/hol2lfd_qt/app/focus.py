"""Autofocus as a user action: the distance of best focus of a recipe's hologram.

``hol2lfd focus`` and the GUI's autofocus button call :func:`find_focus`; the search
itself is :func:`hol2lfd_qt.optics.focus.autofocus` (a Progress generator returning a
:class:`~hol2lfd_qt.optics.focus.FocusResult`).
"""

from __future__ import annotations

from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.optics.focus import METRICS, FocusResult, autofocus, plot_focus
from hol2lfd_qt.optics.params import AngleAperture, ViewAngles
from hol2lfd_qt.progress import CancelToken

__all__ = [
    "FOCUS_RANGE",
    "METRICS",
    "FocusResult",
    "autofocus",
    "find_focus",
    "focus_range",
    "plot_focus",
]

#: Without a range, autofocus searches z within these factors of the recipe's distance.
FOCUS_RANGE = (0.5, 1.5)


def focus_range(distance_m: float) -> tuple[float, float]:
    """The z range searched around ``distance_m`` (metres, min < max).

    >>> focus_range(-2.0)
    (-3.0, -1.0)

    Parameters
    ----------
    distance_m : float
        The recipe's distance, metres.

    Returns
    -------
    (float, float)
    """
    a, b = (distance_m * f for f in FOCUS_RANGE)
    return (min(a, b), max(a, b))


def find_focus(
    recipe: Recipe,
    hologram: Hologram,
    *,
    z_range_m: tuple[float, float] | None = None,
    at: ViewAngles | None = None,
    aperture: AngleAperture | None = None,
    metric: str = "tenengrad",
    roi: tuple[float, float, float, float] | None = None,
    cancel: CancelToken | None = None,
):
    """Autofocus over ``z_range_m`` (a generator; ``drive`` it; returns a FocusResult).

    Parameters
    ----------
    recipe : Recipe
        Its config (zero padding) and, without ``z_range_m``, its distance
        (:func:`focus_range`).
    hologram : Hologram
    z_range_m : (float, float), optional
        Search range, metres.
    at : ViewAngles, optional
        The direction band's θ (default 0).
    aperture : AngleAperture, optional
        Its half-angle (default ψ = 0: the whole band; a sweep's small aperture has too
        little resolution to rank distances on small holograms).
    metric : str
        One of :data:`METRICS`.
    roi : (x0, y0, x1, y1), optional
        Region of the image the metric looks at (fractions, y down).
    cancel : CancelToken, optional

    Returns
    -------
    generator
        Of Progress events (stage "focus"); returns the FocusResult.
    """
    z = z_range_m if z_range_m is not None else focus_range(recipe.sweep.distance_m)
    kwargs = {"roi": tuple(roi)} if roi is not None else {}
    return autofocus(
        hologram,
        recipe.config,
        z_range_m=tuple(z),
        h_angle_deg=(at or ViewAngles()).h_deg,
        aperture_deg=(aperture or AngleAperture(0.0)).deg,
        metric=metric,
        cancel=cancel,
        **kwargs,
    )
