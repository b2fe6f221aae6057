"""The application layer: the front door every route (CLI, GUI, batch, CTC) goes through.

One function per user action, each taking the one :class:`Recipe` (or its SHT/CTC
counterpart); the routes above (``commands/``, ``gui/``, ``ctc/``) import this package
and never ``optics/``, ``sht/``, ``synth/`` or ``quilt/`` (an import-linter contract).

User actions::

    load_hologram(recipe, data_dir=) -> Hologram                     app.pipeline
    read_hologram(real, imag, config=) / load_pair(real, imag, config=) -> (holo, config)
    render_one(recipe, hologram, at=, aperture=, engine=) -> ViewResult    app.views
    view_file(recipe, at, aperture, out) -> Path; write_one(recipe, view, path)
    run_recipe(recipe, ...) / run_recipe_staged(recipe, out_dir, ...)  (the sweep)
    check_views(recipe, hologram) -> SweepCheck                        app.views
    find_focus(recipe, hologram, z_range_m=, ...) -> FocusResult       app.focus
    sht_plan / sht_field / sht_views / write_sht_views / sht_quilt     app.sht (SHTSpec)
    nrsh_view / pixel_window / clip_levels / apply_clip / quantise     app.nrsh (CTC)
    layout_for(cols, rows, device=, width=, height=) -> QuiltLayout    app.devices
    quilt_from_views(views, layout, fit=, tone=) -> quilt              app.quilts
    send(display, quilt, layout) -> generator                          app.pipeline

Parameters: :mod:`hol2lfd_qt.app.fields` (the one table: bounds, defaults, labels,
help; flags, document checks and GUI ranges made from it). Tagged types:
``AngleAperture`` (ψ, degrees) / ``PixelAperture`` (rows x cols), ``ViewAngles`` (θ, φ) /
``PixelPosition`` (h, v). Recipes: ``Recipe``, ``recipe_from_dict``, presets.
No Qt here.
"""

import importlib

#: Exported name -> the submodule that defines it (imported on first use, so that
#: ``import hol2lfd_qt.app.fields`` or a command's ``--help`` does not load the engines).
_EXPORTS = {
    "AngleAperture": "hol2lfd_qt.app.views",
    "Aperture": "hol2lfd_qt.app.views",
    "aperture_of": "hol2lfd_qt.app.views",
    "check_views": "hol2lfd_qt.app.views",
    "DatasetSpec": "hol2lfd_qt.app.specs",
    "fields": "hol2lfd_qt.app.fields",
    "find_focus": "hol2lfd_qt.app.focus",
    "focus_range": "hol2lfd_qt.app.focus",
    "FocusResult": "hol2lfd_qt.app.focus",
    "layout_for": "hol2lfd_qt.app.devices",
    "list_presets": "hol2lfd_qt.app.presets",
    "load_hologram": "hol2lfd_qt.app.loading",
    "load_pair": "hol2lfd_qt.app.loading",
    "load_preset": "hol2lfd_qt.app.presets",
    "OutputSpec": "hol2lfd_qt.app.specs",
    "PixelAperture": "hol2lfd_qt.app.views",
    "PixelPosition": "hol2lfd_qt.app.views",
    "Preset": "hol2lfd_qt.app.presets",
    "quilt_from_sweep": "hol2lfd_qt.app.pipeline",
    "quilt_from_views": "hol2lfd_qt.app.quilts",
    "QuiltLayout": "hol2lfd_qt.app.quilts",
    "QuiltSpec": "hol2lfd_qt.app.specs",
    "read_hologram": "hol2lfd_qt.app.loading",
    "Recipe": "hol2lfd_qt.app.recipe",
    "recipe_from_dict": "hol2lfd_qt.app.parse",
    "RecipeResult": "hol2lfd_qt.app.pipeline",
    "render_one": "hol2lfd_qt.app.views",
    "run_recipe": "hol2lfd_qt.app.pipeline",
    "run_recipe_staged": "hol2lfd_qt.app.pipeline",
    "save_preset": "hol2lfd_qt.app.presets",
    "send": "hol2lfd_qt.app.pipeline",
    "SweepCheck": "hol2lfd_qt.app.views",
    "SweepParams": "hol2lfd_qt.app.views",
    "SweepResult": "hol2lfd_qt.app.views",
    "view_file": "hol2lfd_qt.app.views",
    "ViewAngles": "hol2lfd_qt.app.views",
    "Viewpoint": "hol2lfd_qt.app.views",
    "ViewResult": "hol2lfd_qt.app.views",
    "write_one": "hol2lfd_qt.app.views",
}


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
    "load_pair",
    "load_preset",
    "quilt_from_sweep",
    "quilt_from_views",
    "read_hologram",
    "recipe_from_dict",
    "render_one",
    "run_recipe",
    "run_recipe_staged",
    "save_preset",
    "send",
    "view_file",
    "write_one",
]


def __getattr__(name: str):
    """The exported ``name``, from its submodule (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hol2lfd_qt.app' has no attribute {name!r}")
    if name == "fields":
        return importlib.import_module(module)
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted(__all__)
