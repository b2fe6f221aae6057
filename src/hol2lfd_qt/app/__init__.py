"""The application layer: the front door every route (CLI, GUI, batch, CTC) goes through.

One function per user action, each taking the one :class:`Recipe` (or its SHT/CTC
counterpart); the routes above (``commands/``, ``gui/``, ``ctc/``) import this package
and never ``optics/``, ``sht/``, ``synth/`` or ``quilt/`` (an import-linter contract).

User actions::

    load_hologram(recipe, data_dir=) -> Hologram                     app.pipeline
    render_one(recipe, hologram, at=, aperture=, engine=) -> ViewResult    app.views
    view_file(recipe, at, aperture, out) -> Path; write_one(recipe, view, path)
    run_recipe(recipe, ...) / run_recipe_staged(recipe, out_dir, ...)  (the sweep)
    check_views(recipe, hologram) -> SweepCheck                        app.views
    find_focus(recipe, hologram, z_range_m=, ...) -> FocusResult       app.focus
    sht_plan / sht_field / sht_views / write_sht_views / sht_quilt     app.sht (SHTSpec)
    nrsh_view / pixel_window / clip_levels / apply_clip / quantise     app.nrsh (CTC)
    layout_for(cols, rows, device=, width=, height=) -> QuiltLayout    app.recipe
    quilt_from_views(views, layout, fit=, tone=) -> quilt              app.quilts
    send(display, quilt, layout) -> generator                          app.pipeline

Parameters: :mod:`hol2lfd_qt.app.fields` (the one table: bounds, defaults, labels,
help; flags, document checks and GUI ranges made from it). Tagged types:
``AngleAperture`` (ψ, degrees) / ``PixelAperture`` (rows x cols), ``ViewAngles`` (θ, φ) /
``PixelPosition`` (h, v). Recipes: ``Recipe``, ``recipe_from_dict``, presets.
No Qt here.
"""

from hol2lfd_qt.app import fields
from hol2lfd_qt.app.focus import FocusResult, find_focus, focus_range
from hol2lfd_qt.app.parse import recipe_from_dict
from hol2lfd_qt.app.pipeline import (
    RecipeResult,
    load_hologram,
    quilt_from_sweep,
    run_recipe,
    run_recipe_staged,
    send,
)
from hol2lfd_qt.app.presets import Preset, list_presets, load_preset, save_preset
from hol2lfd_qt.app.quilts import QuiltLayout, quilt_from_views
from hol2lfd_qt.app.recipe import Recipe, layout_for
from hol2lfd_qt.app.specs import DatasetSpec, OutputSpec, QuiltSpec
from hol2lfd_qt.app.views import (
    AngleAperture,
    Aperture,
    PixelAperture,
    PixelPosition,
    SweepCheck,
    SweepParams,
    SweepResult,
    ViewAngles,
    Viewpoint,
    ViewResult,
    aperture_of,
    check_views,
    render_one,
    view_file,
    write_one,
)

__all__ = [
    "AngleAperture",
    "Aperture",
    "DatasetSpec",
    "FocusResult",
    "OutputSpec",
    "PixelAperture",
    "PixelPosition",
    "Preset",
    "QuiltLayout",
    "QuiltSpec",
    "Recipe",
    "RecipeResult",
    "SweepCheck",
    "SweepParams",
    "SweepResult",
    "ViewAngles",
    "ViewResult",
    "Viewpoint",
    "aperture_of",
    "check_views",
    "fields",
    "find_focus",
    "focus_range",
    "layout_for",
    "list_presets",
    "load_hologram",
    "load_preset",
    "quilt_from_sweep",
    "quilt_from_views",
    "recipe_from_dict",
    "render_one",
    "run_recipe",
    "run_recipe_staged",
    "save_preset",
    "send",
    "view_file",
    "write_one",
]
