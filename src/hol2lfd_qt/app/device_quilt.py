"""The quilt to render for a connected display: the one it reports, else the catalogue's.

A connected Looking Glass (HoloPlay Service or Bridge) reports its ``defaultQuilt``; a
real 16" Gen3 landscape reports 8 × 6 in 7680 × 4320 where the published table says 7 × 7
in 5999² (:func:`hol2lfd_qt.lgp.models.quilt_to_render`). A sweep sent to a display
(:func:`hol2lfd_qt.app.pipeline.run_recipe` with ``display=``) and the live session
render for that quilt when the recipe's views are the catalogue's (or already the
device's) grid and no other quilt size is set; a recipe with views or a size of its own
keeps them. With nothing connected, or a display reporting the catalogue's quilt,
nothing changes.
"""

from __future__ import annotations

from dataclasses import replace

from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.lgp.models import QuiltChoice, quilt_to_render
from hol2lfd_qt.quilt import QuiltLayout

__all__ = ["QuiltChoice", "display_info", "for_display", "quilt_to_render"]


def display_info(display):
    """``display.info()``, or None when it has none or cannot say (no quilt reported).

    Parameters
    ----------
    display : object
        A ``hol2lfd_qt.lgp`` display (or a live sink wrapping one), or None.

    Returns
    -------
    DisplayInfo or None
    """
    display = getattr(display, "display", display)  # a LiveSink's display
    info = getattr(display, "info", None)
    if not callable(info):
        return None
    try:
        return info()
    except Hol2LFDError:
        return None


def for_display(recipe: Recipe, info) -> tuple[Recipe, QuiltLayout, QuiltChoice]:
    """The recipe and layout to render for a display reporting ``info``.

    Parameters
    ----------
    recipe : Recipe
    info : DisplayInfo or None
        What the display reports (:func:`display_info`); None: nothing connected.

    Returns
    -------
    (Recipe, QuiltLayout, QuiltChoice)
        With the device's quilt: the recipe with its views (cols × rows) and quilt size,
        and the device's layout; else the recipe and ``recipe.layout()`` unchanged.
        The choice says where the quilt came from (``choice.detail`` for a log line).
    """
    choice = quilt_to_render(info, model=recipe.device)
    own = recipe.layout()
    lay = choice.layout
    if choice.source != "device" or lay == own:
        return recipe, own, choice
    q, sw = recipe.quilt, recipe.sweep
    sized = q.width is not None and q.height is not None
    if sized and (q.width, q.height) != (lay.width, lay.height):
        return recipe, own, choice  # a size of the recipe's own
    catalogue = quilt_to_render(None, model=recipe.device).layout
    if (sw.cols, sw.rows) not in ((catalogue.cols, catalogue.rows), (lay.cols, lay.rows)):
        return recipe, own, choice  # views of the recipe's own
    recipe = recipe.replace(
        sweep=sw.replace(cols=lay.cols, rows=lay.rows),
        quilt=replace(q, width=lay.width, height=lay.height),
    )
    return recipe, lay, choice
