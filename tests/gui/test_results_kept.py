"""Results are never lost by a later action (issue 14, findings 4 and 5).

Before: cancelling a second run threw away the first, complete quilt; an SHT quilt silently
replaced the sweep's, the Quilt page still named the sweep and Save As proposed the sweep's
file name.
"""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import (
    WAIT_MS,
    load_ok,
    run_job,
    run_sweep,
    set_sweep,
    use_points_csv,
    wait_plan,
    wait_valid,
)

pytestmark = pytest.mark.gui


def test_cancelled_second_run_keeps_the_first_quilt(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    assert run_sweep(qtbot, window) == "result"
    first = window.model.current_quilt()
    first_quilt, first_result = first.quilt.copy(), window.model.result
    assert [q.name for q in window.model.quilts] == [first.name]

    # a second, longer run, cancelled (Esc) as soon as its first view arrives
    set_sweep(qtbot, window, cols=6, rows=2, theta=8)
    wait_valid(qtbot, window, True)
    run = window.pages["run"]
    run.view_done.connect(lambda _v: run.cancel())
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    assert fin.args[0] == "cancelled"
    assert window.model.quilts == [first]
    assert window.model.current_quilt() is first
    np.testing.assert_array_equal(window.model.quilt, first_quilt)
    assert window.model.result is first_result
    quilt_page = window.pages["quilt"]
    assert quilt_page.view.has_image and first.name in quilt_page.info.text()
    assert f"the quilt {first.name} is kept" in window.status_text()


def test_failed_run_keeps_the_quilt(qtbot, window, pair128, monkeypatch):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    assert run_sweep(qtbot, window) == "result"
    first = window.model.current_quilt()

    import hol2lfd_qt.app.pipeline as pipeline

    def broken(*_a, **_k):
        raise MemoryError("no memory left for the quilt")

    monkeypatch.setattr(pipeline, "quilt_from_sweep", broken)
    assert run_sweep(qtbot, window) == "error"
    assert window.model.quilts == [first] and window.model.current_quilt() is first
    assert window.model.status.state == "error"


def test_each_quilt_is_its_own_named_item_and_save_as_proposes_its_name(
    qtbot, window, pair128, tmp_path, monkeypatch
):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    assert run_sweep(qtbot, window) == "result"
    sweep_item = window.model.current_quilt()
    assert sweep_item.kind == "sweep"

    sht = window.pages["sht"]
    window.show_page("sht")
    wait_plan(qtbot, sht)
    use_points_csv(qtbot, sht, tmp_path)
    sht.wavelength.setValue(500.0)
    sht.radius.setValue(5.0)
    wait_plan(qtbot, sht)
    assert run_job(qtbot, sht, sht.run_button, "field") == "result"
    sht.cols.setValue(2)
    sht.rows.setValue(1)
    sht.pixels.setValue(64)
    assert run_job(qtbot, sht, sht.views_button, "views") == "result"

    items = window.model.quilts
    assert [q.kind for q in items] == ["sweep", "sht"]
    assert items[0] is sweep_item and items[0].name != items[1].name
    quilt_page = window.pages["quilt"]
    window.show_page("quilt")
    assert quilt_page.items.count() == 2
    assert items[1].name in quilt_page.info.text() and "sht" in quilt_page.info.text()
    assert quilt_page.default_filename().startswith(items[1].name + "_qs2x1")

    # Save As proposes the selected item's own file name
    proposed = []

    def fake_dialog(_parent, _caption, start, _filter):
        proposed.append(start)
        return "", ""

    from PySide6.QtWidgets import QFileDialog

    monkeypatch.setattr(QFileDialog, "getSaveFileName", staticmethod(fake_dialog))
    qtbot.keyClick(window, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    assert proposed[-1].endswith(quilt_page.default_filename())
    # choosing the sweep item in the drop-down shows it, and Save As follows
    quilt_page.items.setCurrentIndex(0)
    quilt_page.items.activated.emit(0)
    assert window.model.current_quilt() is sweep_item
    assert sweep_item.name in quilt_page.info.text()
    qtbot.mouseClick(quilt_page.save_button, Qt.MouseButton.LeftButton)
    assert proposed[-1].rsplit("/", 1)[-1].startswith(sweep_item.name + "_qs2x1")
