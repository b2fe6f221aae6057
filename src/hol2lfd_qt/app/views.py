"""One view of a recipe: rendered, named as NRSH names it, written as the recipe says.

The user action "render one view" of every route (``hol2lfd render``, the GUI's single
views, the CTC workflows through :mod:`hol2lfd_qt.app.nrsh`): the recipe gives the
hologram, config, distance, view model and engine; the view's place is a tagged
:class:`~hol2lfd_qt.optics.params.ViewAngles` (θ, φ) or, with a pixel aperture, a
:class:`~hol2lfd_qt.optics.params.PixelPosition` (h, v); the aperture a tagged
:class:`~hol2lfd_qt.optics.params.AngleAperture` (ψ) or
:class:`~hol2lfd_qt.optics.params.PixelAperture` (rows x cols). The window is computed and
checked once (:func:`hol2lfd_qt.optics.sweep.view_check`) and handed to the engine.
"""

from __future__ import annotations

from pathlib import Path

from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.naming import nrsh_name
from hol2lfd_qt.optics.params import (
    AngleAperture,
    Aperture,
    PixelAperture,
    PixelPosition,
    SweepParams,
    ViewAngles,
    Viewpoint,
    aperture_of,
    resolve_engine,
)
from hol2lfd_qt.optics.preview import Previewer, PreviewImage
from hol2lfd_qt.optics.sweep import (
    SweepCheck,
    SweepResult,
    ViewResult,
    check_sweep,
    render_view,
    run_sweep,
    validate_sweep,
    write_sweep,
    write_view,
)
from hol2lfd_qt.progress import CancelToken

__all__ = [
    "AngleAperture",
    "Aperture",
    "PixelAperture",
    "PixelPosition",
    "PreviewImage",
    "Previewer",
    "SweepCheck",
    "SweepParams",
    "SweepResult",
    "ViewAngles",
    "ViewResult",
    "Viewpoint",
    "aperture_of",
    "check_sweep",
    "check_views",
    "render_one",
    "sweep_views",
    "validate_sweep",
    "validate_views",
    "view_file",
    "write_one",
    "write_sweep",
    "write_view",
]


def _engine_args(at: Viewpoint, aperture: Aperture) -> tuple[float, float, object]:
    """The engines' (h_angle_deg, v_angle_deg, aperture_deg) of a tagged view and aperture
    (in NRSH's pixel mode the angle arguments hold the position)."""
    if isinstance(aperture, PixelAperture) != isinstance(at, PixelPosition):
        if isinstance(aperture, PixelAperture):
            raise ParameterError(
                "a pixel-mode aperture is placed with --h-pos/--v-pos, not with angles",
                field="aperture",
            )
        raise ParameterError(
            "--h-pos/--v-pos place a pixel-mode aperture (--aperture RxC)", field="h_pos"
        )
    h, v = at.engine_value
    return h, v, aperture.engine_value


def render_one(
    recipe: Recipe,
    hologram: Hologram,
    at: Viewpoint | None = None,
    *,
    aperture: Aperture | None = None,
    engine: str | None = None,
    clip: tuple[float, float] | None = None,
    cancel: CancelToken | None = None,
    on_progress=None,
) -> ViewResult:
    """Render one view of ``recipe`` (NRSH semantics: this view's own clip levels).

    Parameters
    ----------
    recipe : Recipe
        Config, distance, view model, engine and ψ (``recipe.sweep``).
    hologram : Hologram
        The field (:func:`hol2lfd_qt.app.load_hologram`).
    at : ViewAngles or PixelPosition, optional
        Where the view is (default θ = φ = 0, or the centre for a pixel aperture).
    aperture : AngleAperture or PixelAperture, optional
        Default: the sweep's ψ.
    engine : str, optional
        ``auto``, ``fast`` or ``reference``; default the recipe's, then resolved for the
        view model and aperture (a pixel aperture needs the reference engine).
    clip : (float, float), optional
        Clip levels to reuse.
    cancel : CancelToken, optional
    on_progress : callable, optional
        Receives the engine's "fft" events.

    Returns
    -------
    ViewResult

    Raises
    ------
    ApertureOutOfBounds
        Before any work, when the window does not fit.
    ParameterError
        A pixel aperture placed by angles, or a position without a pixel aperture.
    """
    sw = recipe.sweep
    aperture = sw.aperture if aperture is None else aperture_of(aperture)
    if at is None:
        at = PixelPosition() if isinstance(aperture, PixelAperture) else ViewAngles()
    h, v, a = _engine_args(at, aperture)
    return render_view(
        hologram,
        recipe.config,
        distance_m=sw.distance_m,
        h_angle_deg=h,
        v_angle_deg=v,
        aperture_deg=a,
        view=sw.view,
        engine=resolve_engine(engine or sw.engine, sw.view, aperture),
        float64_phase=sw.float64_phase,
        clip=clip,
        cancel=cancel,
        on_progress=on_progress,
    )


def view_file(
    recipe: Recipe, at: Viewpoint, aperture: Aperture, out: str | Path | None = None
) -> Path:
    """Where :func:`write_one` writes: ``out`` when it is a ``.png``, else NRSH's name
    (``<prefix><config>_<h>_<v>_<aperture>_<z>.png``) in the folder ``out`` (default .).

    Parameters
    ----------
    recipe : Recipe
        Its config name, prefix and distance.
    at : ViewAngles or PixelPosition
        Where the view is.
    aperture : AngleAperture or PixelAperture
        Its aperture.
    out : path, optional
        A .png file, or a folder.

    Returns
    -------
    Path
    """
    out = Path(out) if out is not None else Path(".")
    if out.suffix.lower() == ".png":
        return out
    h, v, a = _engine_args(at, aperture_of(aperture))
    config = recipe.config
    stem = nrsh_name(
        config.name,
        h_angle_deg=h,
        v_angle_deg=v,
        aperture=a,
        distance_m=recipe.sweep.distance_m,
        prefix=str(config.extra.get("name_prefix", "") or ""),
    )
    return out / f"{stem}.png"


def write_one(recipe: Recipe, view: ViewResult, path: str | Path) -> list[Path]:
    """Write one view as the recipe's outputs say: the PNG, and with ``output.npy`` the
    float image beside it (``.npy``). Returns the paths written.

    Parameters
    ----------
    recipe : Recipe
        Its config (bit depth) and outputs.
    view : ViewResult
        The view.
    path : path
        The PNG.

    Returns
    -------
    list of Path
    """
    path = Path(path)
    png = write_view(view, recipe.config, path, npy=recipe.output.npy)
    return [png, path.with_suffix(".npy")] if recipe.output.npy else [png]


def sweep_views(
    hologram: Hologram,
    config,
    sweep: SweepParams,
    *,
    cancel: CancelToken | None = None,
    reduce_image=None,
    **kwargs,
):
    """Every view of ``sweep`` (a generator; ``drive`` it; returns the SweepResult):
    :func:`hol2lfd_qt.optics.sweep.run_sweep`, for the routes that render a sweep of
    their own making (the CTC video's frames); recipes run through
    :func:`hol2lfd_qt.app.pipeline.run_recipe`.

    Parameters
    ----------
    hologram : Hologram
        The field.
    config : NRSHConfig
        The reconstruction settings.
    sweep : SweepParams
        The views.
    cancel : CancelToken, optional
        Checked between FFT steps.
    reduce_image : callable, optional
        See ``run_sweep``.
    **kwargs
        Further ``run_sweep`` keywords.

    Yields
    ------
    Progress
        The sweep's events; the generator returns the SweepResult.
    """
    return (
        yield from run_sweep(
            hologram, config, sweep, cancel=cancel, reduce_image=reduce_image, **kwargs
        )
    )


def check_views(recipe: Recipe, hologram: Hologram, sweep: SweepParams | None = None):
    """Whether each view of the recipe's sweep (or ``sweep``) fits, without any work
    (:func:`hol2lfd_qt.optics.sweep.check_sweep`): the GUI's live check.

    Parameters
    ----------
    recipe : Recipe
        Its sweep.
    hologram : Hologram
        Shape, pitch, wavelengths.
    sweep : SweepParams, optional
        Instead of the recipe's.

    Returns
    -------
    SweepCheck
    """
    return check_sweep(hologram, sweep if sweep is not None else recipe.sweep)


def validate_views(recipe: Recipe, hologram: Hologram) -> SweepCheck:
    """:func:`check_views`, raising ApertureOutOfBounds as the sweep itself would.

    Parameters
    ----------
    recipe : Recipe
        Its sweep.
    hologram : Hologram
        Shape, pitch, wavelengths.

    Returns
    -------
    SweepCheck
    """
    return validate_sweep(hologram, recipe.sweep)
