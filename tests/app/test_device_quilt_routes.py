"""The device's own quilt in the routes: with a display connected, the sweep sent to it
(``run_recipe(display=)``) and the live session render for the quilt the display reports
(a 16" Gen3 landscape mock reports 8 × 6 in 7680 × 4320; the catalogue says 7 × 7 in
5999²); with nothing connected, or views of the recipe's own, the catalogue's."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tests.points_preset import write_points_preset

from hol2lfd_qt.app.device_quilt import display_info, for_display
from hol2lfd_qt.app.devices import device_sweep_defaults
from hol2lfd_qt.app.live import LiveSession
from hol2lfd_qt.app.loading import load_hologram
from hol2lfd_qt.app.pipeline import run_recipe
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.lgp.mock import MockService
from hol2lfd_qt.lgp.models import get_model
from hol2lfd_qt.lgp.service import ServiceDisplay
from hol2lfd_qt.progress import drive

GEN3 = "gen3-16-landscape"


@pytest.fixture(scope="module")
def gen3_info():
    with MockService(model=GEN3) as mock, ServiceDisplay(mock.address, timeout_s=5) as lkg:
        return lkg.info()


@pytest.fixture(scope="module")
def recipe(tmp_path_factory):
    """The points preset as the Gen3's catalogue sweep (7 × 7 views over its cone)."""
    d = tmp_path_factory.mktemp("gen3")
    r = load_preset(write_points_preset(d, d / "data")).with_files(d / "data")
    sw = device_sweep_defaults(GEN3)
    r = r.replace(device=GEN3, quilt=replace(r.quilt, width=None, height=None))
    r = r.with_sweep(**sw, skip_out_of_bounds=True)
    return r.with_sweep(h_range_deg=(-4.0, 4.0))


@pytest.fixture(scope="module")
def hologram(recipe):
    return load_hologram(recipe)


class Shown:
    """A display reporting ``info`` that keeps the layouts it is shown."""

    transport = "recorder"

    def __init__(self, info):
        self._info = info
        self.layouts = []
        self.shapes = []

    def info(self):
        return self._info

    def show(self, quilt, layout):
        self.layouts.append(layout)
        self.shapes.append(np.shape(quilt))


def test_the_sweep_sent_to_a_gen3_renders_for_its_reported_quilt(recipe, hologram, gen3_info):
    assert (recipe.sweep.cols, recipe.sweep.rows) == (7, 7)
    assert recipe.layout() == get_model(GEN3).quilt  # the catalogue's 5999²
    display = Shown(gen3_info)
    res = drive(run_recipe(recipe, hologram=hologram, display=display))
    lay = display.layouts[0]
    assert (lay.cols, lay.rows, lay.width, lay.height) == (8, 6, 7680, 4320)
    assert lay == get_model(GEN3).device_quilt == res.layout
    assert (
        display.shapes == [(4320, 7680, 3)] and len(res.sweep.views) + len(res.sweep.skipped) == 48
    )
    assert (res.recipe.sweep.cols, res.recipe.sweep.rows) == (8, 6)


def test_without_a_display_or_with_views_of_its_own_nothing_changes(recipe, gen3_info):
    same, lay, choice = for_display(recipe, None)
    assert same is recipe and lay == recipe.layout() and choice.source == "catalogue"
    own = recipe.with_sweep(cols=5, rows=3)
    same, lay, choice = for_display(own, gen3_info)
    assert same is own and lay == own.layout() and choice.source == "device"
    assert display_info(object()) is None and display_info(None) is None


def test_a_portrait_reporting_its_catalogue_quilt_changes_nothing(recipe):
    with MockService(model="portrait") as mock, ServiceDisplay(mock.address) as lkg:
        info = lkg.info()
    r = recipe.replace(device="portrait").with_sweep(cols=8, rows=6)
    same, lay, _ = for_display(r, info)
    assert same is r and lay == r.layout()


def test_the_live_session_renders_for_the_reported_quilt(recipe, hologram, gen3_info):
    display = Shown(gen3_info)
    with LiveSession(recipe, display, hologram=hologram, coarse_views=0) as s:
        events = s.wait(s.submit(), timeout=300)
    assert [e.kind for e in events] == ["full"]
    lay = events[-1].quilt.layout
    assert (lay.cols, lay.rows, lay.width, lay.height) == (8, 6, 7680, 4320)
    assert display.layouts == [lay] and (s.recipe.sweep.cols, s.recipe.sweep.rows) == (8, 6)
