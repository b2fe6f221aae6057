"""The window's state is one evented recipe (issue 21, 6): the sweep, colour, files and
display model live in the model's RecipeState, each field with its own typed event, and
the Recipe the Run page hands to the engine is made of it."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

pytestmark = pytest.mark.gui


def test_a_field_typed_by_the_person_fires_that_fields_event_only(qtbot, window, pair128):

    state = window.model.state
    seen: dict[str, list] = {"sweep": [], "colour": [], "device": [], "real": []}
    for name, got in seen.items():
        getattr(state.events, name).connect(lambda new, _old, got=got: got.append(new))
    params = window.pages["params"]
    window.show_page("params")
    edit = params.distance.lineEdit()
    edit.selectAll()
    qtbot.keyClicks(edit, "2.5")
    qtbot.keyClick(edit, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: not params._timer.isActive(), timeout=10_000)
    assert seen["sweep"] and seen["sweep"][-1].distance_m == pytest.approx(2.5e-3)
    assert seen["colour"] == [] and seen["device"] == [] and seen["real"] == []
    n = len(seen["sweep"])
    params.validate()  # the same fields again: no event (only changes are events)
    assert len(seen["sweep"]) == n
    params.colour.setCurrentIndex(params.colour.findData("G"))
    qtbot.waitUntil(lambda: seen["colour"] == ["G"], timeout=10_000)
    disp = window.pages["display"]
    disp.model_combo.setCurrentIndex(disp.model_combo.findData("go"))
    assert seen["device"][-1] == "go"
    # the model's attributes are the state's fields, and the recipe is made of them
    assert window.model.params is state.sweep and window.model.device == "go"
    with pytest.raises(Exception, match="load a hologram first"):
        window.model.recipe()  # no hologram (no config) yet


def test_the_recipe_is_made_of_the_state(qtbot, window, pair128):
    from hol2lfd_qt.app.recipe import Recipe

    real, imag, cfg = pair128
    page = window.pages["input"]
    page.set_files(str(real), str(imag), str(cfg))
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=60_000)
    params = window.pages["params"]
    qtbot.waitUntil(lambda: not params._timer.isActive(), timeout=10_000)
    recipe = window.model.recipe()
    st = window.model.state
    assert isinstance(recipe, Recipe)
    assert recipe.sweep is st.sweep and recipe.config is st.config
    assert (recipe.real, recipe.imag, recipe.colour) == (st.real, st.imag, st.colour)
    assert recipe.name == "scene128" and recipe.source == "gui"
