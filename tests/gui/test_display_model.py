"""The Display page's model reaches the session (issue 13): picking a Looking Glass model, or
connecting to a mock of one, makes it the recipe's ``device``: the Parameters page shows it
and takes its view count and view cone (unless the person set them), the Quilt page
assembles at its layout. The Display page reports through the one status model: its errors
reach the banner, the status bar and the Log with their time.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import WAIT_MS, load_ok, wait_valid

pytestmark = pytest.mark.gui

STAMP = re.compile(r"^\d\d:\d\d:\d\d ERROR ", re.M)


def pick_model(qtbot, disp, key: str) -> None:
    """Choose ``key`` in the Display page's Model box with the keyboard, as a person does."""
    combo = disp.model_combo
    combo.setFocus()
    target = combo.findData(key)
    assert target >= 0
    while combo.currentIndex() != target:
        qtbot.keyClick(combo, Qt.Key.Key_Down if combo.currentIndex() < target else Qt.Key.Key_Up)


def test_picking_go_sets_the_sweep_and_the_quilt_layout(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    params, run, disp = (window.pages[k] for k in ("params", "run", "display"))
    assert "Portrait layout" in params.device_label.text()
    window.show_page("display")
    emitted = []
    disp.device_model.connect(emitted.append)
    pick_model(qtbot, disp, "go")  # Down arrow through the models before it
    assert emitted[-1] == "go"
    assert window.model.device == "go"
    # the Parameters page shows the model and takes its views and view cone
    assert params.device_label.text().startswith("Go: 11×6 views, 54° cone")
    assert (params.cols.value(), params.rows.value()) == (11, 6)
    assert params.n_label.text() == "= 66 views"
    assert (params.theta_min.value(), params.theta_max.value()) == (-27.0, 27.0)
    params.engine.setCurrentIndex(params.engine.findData("fast"))
    params.skip.setChecked(True)  # ±27° leaves a 128² hologram: render the views that fit
    wait_valid(qtbot, window, True)
    assert window.model.recipe().device == "go"
    window.show_page("run")
    with qtbot.waitSignal(run.quilt_ready, timeout=WAIT_MS):
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    lay = window.model.layout
    assert (lay.cols, lay.rows, lay.width, lay.height) == (11, 6, 4092, 4092)
    assert lay.aspect == pytest.approx(0.5625)
    assert window.model.quilt.shape == (4092, 4092, 3)
    quilt = window.pages["quilt"]
    assert "11 × 6 views, 4092 × 4092 px" in quilt.info.text()
    assert quilt.default_filename().endswith("_qs11x6a0.5625.png")


def test_the_persons_own_views_stay_when_a_model_is_picked(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    params, disp = window.pages["params"], window.pages["display"]
    window.show_page("params")
    params.cols.setFocus()
    params.cols.selectAll()
    qtbot.keyClicks(params.cols, "3")
    qtbot.keyClick(params.cols, Qt.Key.Key_Return)
    assert params.cols.value() == 3
    window.show_page("display")
    pick_model(qtbot, disp, "gen3-16-landscape")
    assert window.model.device == "gen3-16-landscape"
    assert params.cols.value() == 3  # the person's, kept
    assert params.theta_max.value() == 25.0  # the cone the person left alone: the model's
    assert params.device_label.text().startswith('16" Gen3 landscape: 7×7 views, 50° cone')
    # the real Portrait unit: back to the Portrait layout rule
    pick_model(qtbot, disp, None)
    assert window.model.device is None
    assert "Portrait layout" in params.device_label.text()


def test_the_go_mock_connected_sets_the_model(qtbot, window):
    disp, params = window.pages["display"], window.pages["params"]
    window.show_page("display")
    pick_model(qtbot, disp, "go")
    pick_model(qtbot, disp, None)  # the mock of a real Portrait unit…
    assert window.model.device is None
    disp.model_combo.setCurrentIndex(disp.model_combo.findData("go"))
    with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
        qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)
    assert disp.info.model == "go"
    assert window.model.device == "go" and params.cols.value() == 11
    assert window.status_text().startswith("connect: connected")
    assert "model go" in window.status_text()
    qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)  # stop it
    assert disp.mock is None


def test_display_errors_reach_the_status_bar_and_the_log(qtbot, window):
    disp = window.pages["display"]
    window.show_page("display")
    disp.send()  # what Ctrl+E does with nothing connected
    assert window.model.status.state == "error"
    assert window.status_text() == "error in send: connect to a display first"
    assert disp.status.text() == window.status_text()  # the banner holds the same state…
    assert not disp.status.isVisibleTo(window)  # …but does not repeat the bar's line
    log = window.pages["log"].text.toPlainText()
    line = next(ln for ln in log.splitlines() if "connect to a display first" in ln)
    assert STAMP.match(line), line
    # a connection failure: the same three places
    disp.transport.setCurrentIndex(0)
    disp.address.clear()
    qtbot.keyClicks(disp.address, "ipc:///tmp/h2l-no-such-service-g.ipc")
    qtbot.mouseClick(disp.connect_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.status.job == "connect", timeout=WAIT_MS)
    qtbot.waitUntil(lambda: window.model.status.state == "error", timeout=WAIT_MS)
    assert window.status_text().startswith("error in connect: ")
    assert "h2l-no-such-service-g" in window.pages["log"].text.toPlainText()
    assert len(STAMP.findall(window.pages["log"].text.toPlainText())) >= 2
    # another page's job moves the bar on: the banner now shows the page's last state
    window.model.finish("preview", "θ = 0.0°", page="preview")
    assert disp.status.isVisibleTo(window)
    assert disp.status.text().startswith("error in connect: ")
    assert np.all([disp.connect_button.isEnabled(), disp.display is None])


def test_the_model_and_the_persons_own_views_survive_a_restart(qtbot, pair128):
    from hol2lfd_qt.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    win.show()
    disp, params = win.pages["display"], win.pages["params"]
    win.show_page("display")
    pick_model(qtbot, disp, "go")
    win.show_page("params")
    params.rows.setFocus()
    params.rows.selectAll()
    qtbot.keyClicks(params.rows, "2")
    qtbot.keyClick(params.rows, Qt.Key.Key_Return)
    assert (params.cols.value(), params.rows.value()) == (11, 2)
    win.close()

    again = MainWindow()
    qtbot.addWidget(again)
    p2 = again.pages["params"]
    assert again.model.device == "go"  # the Display page's saved model
    assert (p2.cols.value(), p2.rows.value()) == (11, 2)  # the person's views, not 11 × 6
    assert p2.theta_max.value() == 27.0 and p2.device_label.text().startswith("Go:")
    again.close()


def test_the_sht_quilt_follows_the_display_model(qtbot, window):
    from tests.gui.helpers import run_job, wait_plan

    from hol2lfd_qt.gui.models import quilt_layout

    disp, sht = window.pages["display"], window.pages["sht"]
    window.show_page("display")
    pick_model(qtbot, disp, "go")
    window.show_page("sht")
    wait_plan(qtbot, sht)
    sht.size.setValue(1.0)  # a small object: a quick field
    wait_plan(qtbot, sht)
    assert run_job(qtbot, sht, sht.run_button, "field") == "result"
    sht.cols.setValue(4)
    sht.rows.setValue(2)
    sht.pixels.setValue(32)
    assert run_job(qtbot, sht, sht.views_button, "views") == "result"
    lay = window.model.layout
    assert window.model.quilt_source == "sht"
    # 4 × 2 tiles of the Go's 372 × 682 at its 0.5625 aspect (not the Portrait's 420 × 560)
    assert (lay.cols, lay.rows, lay.width, lay.height) == (4, 2, 4 * 372, 2 * 682)
    assert lay.aspect == pytest.approx(0.5625)
    # the recipe's one rule, for the Go's own grid and without a model
    assert (quilt_layout(11, 6, "go").width, quilt_layout(8, 6).width) == (4092, 3360)


def test_a_quilt_for_another_panel_is_sent_with_a_warning(qtbot, window, pair128):
    """A quilt made for the Portrait (aspect 0.75) sent to a Go (0.5625) is stretched:
    the person is told, and told how to make the right one."""
    from tests.gui.helpers import run_sweep, set_sweep

    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    assert run_sweep(qtbot, window) == "result"
    assert window.model.layout.aspect == pytest.approx(0.75)
    disp = window.pages["display"]
    window.show_page("display")
    for key, stretched in (("portrait", False), ("go", True)):
        disp.model_combo.setCurrentIndex(disp.model_combo.findData(key))
        with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
            qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)
        with qtbot.waitSignal(disp.sent, timeout=WAIT_MS):
            qtbot.keyClick(window, Qt.Key.Key_E, Qt.KeyboardModifier.ControlModifier)
        log = window.pages["log"].text.toPlainText()
        assert ("made for aspect 0.75" in log) is stretched
        assert ("stretched" in window.status_text()) is stretched
        if stretched:
            assert "0.5625" in log and "Ctrl+R" in log
        qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)  # stop it
