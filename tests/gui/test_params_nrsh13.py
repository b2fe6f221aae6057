"""The Parameters page shows the NRSH 13 steps the family and config use (issue 23,
item 3), driven as a person does: drop a WUT display BMP set (written by the synth family
writer) or a binary .mat on the Input page, load it with its config, look at the
Parameters page's read-only rows; a BCOM pair uses none of them."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

pytestmark = pytest.mark.gui

WAIT_MS = 60_000


def load_family(qtbot, window, tmp_path, family, drop):
    from hol2lfd_qt.app.sources import write_family

    made = write_family(family, tmp_path / family, size=64)
    page = window.pages["input"]
    drop(page.real_field, made["files"])
    page.config_field.set_text(str(made["config"]))
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    window.show_page("params")
    params = window.pages["params"]
    params.distance.setValue(made["distance_m"] * 1e3)  # the family's own distance (mm)
    params.aperture.setValue(1.0)
    params.theta_min.setValue(-1)
    params.theta_max.setValue(1)
    params.validate()
    return params.nrsh13.labels


def test_wut_display_set_shows_the_dc_filter_and_the_reference_engine(
    qtbot, window, tmp_path, drop
):
    rows = load_family(qtbot, window, tmp_path, "wut", drop)
    assert window.model.hologram.family == "wut_disp"
    assert rows["DC filter"].text() == "wut, size 0.5"
    assert rows["Colour alignment"].text().startswith("shift_yx_r (0, 0) m")
    assert rows["Binary pre-filter"].text() == "not used"
    assert rows["Engine"].text().startswith("the reference engine runs the WUT DC filter")
    for name in ("resize_fun", "target_res", "clip_min", "clip_max"):
        assert "not the sweep's" in rows[name].text()


def test_binary_mat_shows_the_pre_filter(qtbot, window, tmp_path, drop):
    rows = load_family(qtbot, window, tmp_path, "binary", drop)
    assert rows["Binary pre-filter"].text() == "on (offaxisfilter h)"
    assert rows["DC filter"].text() == "not used"
    assert rows["Engine"].text().startswith("any (the BCOM path")
    # the binary (bool) hologram previews: the views show it, no traceback
    prev = window.pages["preview"]
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_3, Qt.KeyboardModifier.AltModifier)
    assert window.model.hologram.kind == "binary" and not window.errors


def test_a_bcom_pair_uses_none(qtbot, window, pair128):
    real, imag, cfg = pair128
    page = window.pages["input"]
    page.set_files(str(real), str(imag), str(cfg))
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    rows = window.pages["params"].nrsh13.labels
    steps = ("Binary pre-filter", "On-axis conversion", "DC filter", "Twin filter")
    assert [rows[k].text() for k in steps] == ["not used"] * 4


def test_a_wut_sweep_says_the_engine_its_steps_run_on(qtbot, window, tmp_path, drop):
    """The Run page named the sweep fields' engine ("fast") while NRSH 13's WUT steps ran
    on the reference engine: the status and the Log say which engine runs, and why."""
    load_family(qtbot, window, tmp_path, "wut", drop)
    params = window.pages["params"]
    params.cols.setValue(2)
    params.rows.setValue(1)
    params.validate()
    run = window.pages["run"]
    window.show_page("run")
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS):
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    log = window.pages["log"].text.toPlainText()
    assert "sweep: engine: reference (the reference engine runs the WUT DC filter" in log
