"""The device's own quilt: a connected display's reported defaultQuilt is what to render
for; the catalogue notes both the published and the reported quilt of the 16" Gen3."""

from __future__ import annotations

import pytest

from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.interface import DisplayInfo
from hol2lfd_qt.lgp.mock import MockBridge, MockService
from hol2lfd_qt.lgp.models import get_model, quilt_to_render
from hol2lfd_qt.lgp.service import ServiceDisplay
from hol2lfd_qt.quilt import QuiltLayout


def test_the_catalogue_notes_both_quilts_of_the_16in_gen3_landscape():
    m = get_model("gen3-16-landscape")
    assert (m.quilt.cols, m.quilt.rows, m.quilt.width, m.quilt.height) == (7, 7, 5999, 5999)
    d = m.device_quilt
    assert (d.cols, d.rows, d.width, d.height) == (8, 6, 7680, 4320) and d.n_views == 48
    assert m.reported_quilt == d and "8 x 6 in 7680 x 4320" in m.notes
    assert m.to_dict()["device_quilt"] == d.to_dict()
    assert (
        get_model("go").device_quilt is None
        and get_model("go").reported_quilt == get_model("go").quilt
    )


@pytest.mark.parametrize("transport", ["service", "bridge"])
def test_a_connected_gen3_is_rendered_for_with_its_reported_quilt(transport):
    if transport == "service":
        mock, open_ = MockService(model="gen3-16-landscape"), ServiceDisplay
    else:
        mock, open_ = MockBridge(model="gen3-16-landscape", events=False), BridgeDisplay
    with mock, open_(mock.address, timeout_s=5) as lkg:
        info = lkg.info()
    choice = quilt_to_render(info, model="gen3-16-landscape")
    assert choice.source == "device" and transport in choice.detail
    assert (choice.layout.cols, choice.layout.rows) == (8, 6)
    assert (choice.layout.width, choice.layout.height) == (7680, 4320)
    assert choice.layout.aspect == pytest.approx(3840 / 2160)


def test_without_a_display_the_catalogue_then_the_portrait():
    choice = quilt_to_render(None, model="gen3-16-landscape")
    assert choice.source == "catalogue" and choice.layout.width == 5999
    assert quilt_to_render(None).layout == QuiltLayout.portrait()
    # a window or file "display" reports nothing of its own; nor does one without calibration
    window = DisplayInfo(transport="window", default_layout=QuiltLayout.portrait())
    assert quilt_to_render(window, model="go").source == "catalogue"
    uncalibrated = DisplayInfo(
        transport="service", default_layout=QuiltLayout.portrait(), state="nocalibration"
    )
    assert quilt_to_render(uncalibrated, model="go").layout == get_model("go").quilt
