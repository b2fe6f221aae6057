"""Issue 26, item 7 leftovers, driven as a person does: "Use the largest valid angle"
sets both ends of θ; a Batch job whose views fall outside its hologram says what to do
in the window (not a command-line flag), and the window's remedy works."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import batch_page, load_ok, wait_valid

pytestmark = pytest.mark.gui


def test_the_largest_valid_angle_sets_both_ends(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    params = window.pages["params"]
    window.show_page("params")
    params.cols.setValue(4)
    params.rows.setValue(1)
    params.theta_min.setValue(-2)
    params.theta_max.setValue(60)  # only this end is out
    wait_valid(qtbot, window, False)
    m = window.model.check.max_angle_deg
    assert params.fix_button.isVisible() and 2 < m < 60
    qtbot.mouseClick(params.fix_button, Qt.MouseButton.LeftButton)
    wait_valid(qtbot, window, True)
    lo, hi = params.theta_min.value(), params.theta_max.value()
    assert lo == -hi and hi == pytest.approx(int(m * 100) / 100)  # symmetric, at ±m
    assert all(v.valid for v in window.model.check.views)


def test_a_batch_failure_out_of_bounds_says_what_to_do_here(
    qtbot, pair128, presets_dir, tmp_path, preset_factory
):
    preset_factory(presets_dir, "wide", pair128, size=128, cols=3, rows=1, theta=60)
    window, page = batch_page(qtbot, "wide", tmp_path / "out")
    with qtbot.waitSignal(page.finished, timeout=120_000):
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    assert page.jobs[0]["state"] == "failed"
    result = page.table.item(0, 3).text()
    for text in (result, window.status_text()):
        assert "--skip-out-of-bounds" not in text
        assert "Skip views outside the hologram" in text
    assert page.report.jobs[0].error_type == "ApertureOutOfBounds"
    # the remedy it names: tick the box, Run all again
    qtbot.mouseClick(page.skip_box, Qt.MouseButton.LeftButton)
    assert page.skip_box.isChecked()
    with qtbot.waitSignal(page.finished, timeout=120_000):
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    assert page.jobs[0]["state"] == "rendered", page.table.item(0, 3).text()
    assert page.report.jobs[0].skipped_views  # some views skipped, the others rendered
    window.close()


def test_a_batch_job_out_of_bounds_is_narrowed_to_the_angles_that_fit(
    qtbot, pair128, presets_dir, tmp_path, preset_factory
):
    """The Batch page's own remedy: “Use the angles that fit” narrows the failed job's θ
    range to the largest angle the worker reported, and the next Run all renders every
    view (none skipped)."""
    preset_factory(presets_dir, "wide", pair128, size=128, cols=3, rows=1, theta=60)
    window, page = batch_page(qtbot, "wide", tmp_path / "out")
    assert not page.fit_button.isVisible()
    with qtbot.waitSignal(page.finished, timeout=120_000):
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    mx = page.report.jobs[0].max_angle_deg
    assert page.jobs[0]["state"] == "failed" and 0 < mx < 60
    assert f"±{mx:g}°" in page.table.item(0, 3).text() and page.fit_button.isVisible()
    qtbot.mouseClick(page.fit_button, Qt.MouseButton.LeftButton)
    lo, hi = page.jobs[0]["job"].sweep.h_range_deg
    assert lo == -hi and mx - 0.01 <= hi <= mx and not page.fit_button.isVisible()
    assert page.jobs[0]["state"] == "queued"
    with qtbot.waitSignal(page.finished, timeout=120_000):
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    rep = page.report.jobs[0]
    assert rep.state == "rendered" and not rep.skipped_views and rep.views_rendered == 3
    window.close()
