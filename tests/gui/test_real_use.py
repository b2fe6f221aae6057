"""The window in real use, round 3 (issue 26): each numbered finding driven as a person
drives the window — keys, menus, buttons, the file dialogs answered.

2: the preview re-renders when shown with other parameters. 4: input the window refuses
or questions (z = 0, θ backwards, a preset's wrong-size pair, a pair that is not the
preset's, a spurious size message, an old error, Ctrl+O and Enter). 6: work that could be
lost (Ctrl+Q asks; dialogs open in the data folder; Ctrl+S / Ctrl+R say why not).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog, QMessageBox

pytestmark = pytest.mark.gui

WAIT_MS = 60_000  # generous: the machine is shared


def type_into(qtbot, line_edit, text, *, enter: bool = True) -> None:
    line_edit.selectAll()
    qtbot.keyClicks(line_edit, str(text))
    if enter:
        qtbot.keyClick(line_edit, Qt.Key.Key_Return)


def load_with_enter(qtbot, win, real, imag, cfg=None) -> None:
    """Type the pair's paths and press Enter in the last field (no Load click)."""
    page = win.pages["input"]
    type_into(qtbot, page.real_field.edit, real, enter=False)
    qtbot.keyClick(page.real_field.edit, Qt.Key.Key_Tab)
    if cfg is not None:
        type_into(qtbot, page.config_field.edit, cfg, enter=False)
        qtbot.keyClick(page.config_field.edit, Qt.Key.Key_Tab)
    type_into(qtbot, page.imag_field.edit, imag)


def loaded(qtbot, win, shape) -> None:
    qtbot.waitUntil(
        lambda: win.model.hologram is not None and win.model.hologram.shape == shape,
        timeout=WAIT_MS,
    )


def settle(qtbot, win) -> None:
    params = win.pages["params"]
    qtbot.waitUntil(lambda: not params._timer.isActive(), timeout=WAIT_MS)


def alt(qtbot, win, n: int) -> None:
    qtbot.keyClick(win, Qt.Key(Qt.Key.Key_0 + n), Qt.KeyboardModifier.AltModifier)


def choose_preset(qtbot, win, name) -> None:
    page = win.pages["input"]
    page.refresh_presets()
    i = page.preset_combo.findText(name)
    assert i >= 0, name
    page.preset_combo.setCurrentIndex(i)
    page.preset_combo.activated.emit(i)  # what a click on the entry emits


# -- 4: Enter loads; 2: the preview follows the parameters ---------------------------------


def test_enter_loads_and_the_preview_is_never_stale(qtbot, window, pair128):
    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    prev, params = window.pages["preview"], window.pages["params"]
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS):
        alt(qtbot, window, 3)
    assert window.current_page() == "preview" and not prev.out_of_date
    first = prev.renders
    alt(qtbot, window, 2)
    assert window.current_page() == "params"
    type_into(qtbot, params.distance.lineEdit(), f"{params.distance.value() * 1.3:.5f}")
    settle(qtbot, window)
    assert prev.out_of_date  # the picture shown is of the old distance
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS):
        alt(qtbot, window, 3)  # back: it renders the view of the new distance
    qtbot.waitUntil(lambda: not prev.out_of_date, timeout=WAIT_MS)
    assert prev.renders > first


# -- 4: input refused or questioned ---------------------------------------------------------


def test_zero_distance_is_refused_and_backwards_theta_questioned(qtbot, window, pair128):
    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    params = window.pages["params"]
    alt(qtbot, window, 2)
    z0 = f"{params.distance.value():.5f}"  # the scene's distance
    type_into(qtbot, params.distance.lineEdit(), "0")
    settle(qtbot, window)
    assert not params.ok and not window.run_action.isEnabled()
    assert params.status.property("kind") == "error"
    assert "z = 0" in params.status.text() and "fit" not in params.status.text()
    type_into(qtbot, params.distance.lineEdit(), z0)
    type_into(qtbot, params.theta_min.lineEdit(), "2")
    type_into(qtbot, params.theta_max.lineEdit(), "-2")
    settle(qtbot, window)
    assert params.status.property("kind") == "warn", params.status.text()  # not green
    assert "backwards" in params.status.text() and "swap" in params.status.text()


def test_a_preset_refuses_a_pair_of_another_size(
    qtbot, window, pair128, presets_dir, preset_factory
):
    # a preset made for 256² pointed at the 128² files (as dices4k with a 1024² file)
    preset_factory(presets_dir, "big", pair128, size=256, cols=2, rows=1)
    n = len(window.errors)
    choose_preset(qtbot, window, "big")
    qtbot.waitUntil(lambda: len(window.errors) > n, timeout=WAIT_MS)
    text = str(window.errors[-1][1])
    assert "128 × 128" in text and "256 × 256" in text and "scene128_real.exr" in text
    assert window.model.hologram is None and window.model.preset is None
    assert window.model.status.state == "error"


def test_picking_a_preset_then_other_files(
    qtbot, window, pair128, presets_dir, preset_factory, pair_factory, tmp_path
):
    preset_factory(presets_dir, "small", pair128, size=128, cols=2, rows=1)
    choose_preset(qtbot, window, "small")
    loaded(qtbot, window, (128, 128))
    page = window.pages["input"]
    qtbot.waitUntil(lambda: page._loading is None, timeout=WAIT_MS)
    log = window.log_page.text.toPlainText()
    assert "differ in size" not in log  # the fields filled together: no spurious message
    assert window.model.preset is not None and "small" in page.card_labels["Preset"].text()
    # a pair that is not the preset's, with the config synth writes beside it
    other = pair_factory(tmp_path, 64, "other")
    load_with_enter(qtbot, window, other[0], other[1])
    loaded(qtbot, window, (64, 64))
    assert window.model.preset is None
    assert page.card_labels["Preset"].text() == "—"
    assert page.config_field.text() == str(other[2])  # the config beside the files
    assert window.model.config.path is not None and "other" in str(window.model.config.path)


def test_a_fixed_pair_clears_the_old_error(qtbot, window, pair128, pair_factory, tmp_path):
    page = window.pages["input"]
    small = pair_factory(tmp_path, 64, "small")
    real, imag, _cfg = pair128
    type_into(qtbot, page.real_field.edit, real)
    type_into(qtbot, page.imag_field.edit, small[1])  # a mismatched pair
    assert window.model.status.state == "error" and "differ in size" in window.status_text()
    type_into(qtbot, page.imag_field.edit, imag, enter=False)
    qtbot.keyClick(page.imag_field.edit, Qt.Key.Key_Tab)  # fixed (not loaded yet)
    assert window.model.status.state != "error"
    assert "differ" not in window.status_text()
    assert "not loaded yet" in window.status_text()


def test_ctrl_o_takes_the_matching_imaginary_part(
    qtbot, window, pair128, pair_factory, tmp_path, monkeypatch
):
    other = pair_factory(tmp_path, 64, "other")
    page = window.pages["input"]
    page.imag_field.set_text(str(pair128[1]))  # the field already holds another _imag
    asked = []

    def dialog(_parent, caption, *_args, **_kw):
        asked.append(caption)
        return str(other[0]), ""

    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(dialog))
    qtbot.keyClick(window, Qt.Key.Key_O, Qt.KeyboardModifier.ControlModifier)
    assert len(asked) == 1  # only the real part was asked for
    assert page.real_field.text() == str(other[0])
    assert page.imag_field.text() == str(other[1])  # its own _imag, not the old one


# -- 6: work that can be lost -----------------------------------------------------------------


def test_ctrl_q_asks_before_unsaved_quilts_are_lost(qtbot, window, pair128, monkeypatch):
    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    params, run = window.pages["params"], window.pages["run"]
    params.cols.setValue(2)
    params.rows.setValue(1)
    params.theta_min.setValue(-3)
    params.theta_max.setValue(3)
    settle(qtbot, window)
    qtbot.waitUntil(lambda: params.ok, timeout=WAIT_MS)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    assert window.model.quilt is not None
    answers = [QMessageBox.StandardButton.Cancel, QMessageBox.StandardButton.Discard]
    asked = []

    def question(_parent, _title, text, *_a, **_k):
        asked.append(text)
        return answers[len(asked) - 1]

    monkeypatch.setattr(QMessageBox, "question", staticmethod(question))
    qtbot.keyClick(window, Qt.Key.Key_Q, Qt.KeyboardModifier.ControlModifier)
    assert len(asked) == 1 and "not saved" in asked[0]
    assert window.isVisible()  # Cancel: still there, the quilt kept
    assert "not quitting" in window.status_text()
    qtbot.keyClick(window, Qt.Key.Key_Q, Qt.KeyboardModifier.ControlModifier)
    assert len(asked) == 2
    assert not window.isVisible()  # Discard: closed


def test_ctrl_q_quits_at_once_without_unsaved_work(qtbot, window, monkeypatch):
    monkeypatch.setattr(
        QMessageBox, "question", staticmethod(lambda *_a, **_k: pytest.fail("asked"))
    )
    qtbot.keyClick(window, Qt.Key.Key_Q, Qt.KeyboardModifier.ControlModifier)
    assert not window.isVisible()


def test_save_dialogs_open_in_the_data_folder(qtbot, window, tmp_path, monkeypatch):
    data = tmp_path / "data"
    data.mkdir()
    window.model.set_data_dir(data)
    seen = []

    def save_dialog(_parent, _caption, start="", *_a, **_k):
        seen.append(start)
        return "", ""

    monkeypatch.setattr(QFileDialog, "getSaveFileName", staticmethod(save_dialog))
    window.show_page("log")
    qtbot.mouseClick(window.log_page.save_button, Qt.MouseButton.LeftButton)
    assert seen and seen[-1].startswith(str(data))
    assert not window.pages["batch"].out_dir.text().startswith(str(Path.cwd()))


def test_ctrl_s_and_ctrl_r_say_why_not(qtbot, window):
    qtbot.keyClick(window, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    assert "no quilt to save" in window.status_text()
    assert not window.run_action.isEnabled()
    qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    assert "cannot run the sweep" in window.status_text()
    assert "load a hologram" in window.status_text()


# -- 3: the look-around belongs to the quilt shown, and steps at once ------------------------


def sweep(qtbot, win, theta: float) -> None:
    params, run = win.pages["params"], win.pages["run"]
    params.cols.setValue(3)
    params.rows.setValue(1)
    params.theta_min.setValue(-theta)
    params.theta_max.setValue(theta)
    settle(qtbot, win)
    qtbot.waitUntil(lambda: params.ok, timeout=WAIT_MS)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS):
        qtbot.keyClick(win, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)


def expected_lens(win):
    from hol2lfd_qt.gui import display_jobs

    page = win.pages["quilt"]
    cal, lay = page.calibration(), win.model.layout
    nat = display_jobs.native(win.model.quilt, lay, cal)
    return display_jobs.lens_view(nat, cal, lay.n_views, page.alpha_deg())


def test_the_look_around_is_the_selected_quilts_and_steps_from_its_pictures(qtbot, window, pair128):
    import numpy as np

    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    page = window.pages["quilt"]
    sweep(qtbot, window, 2.0)
    with qtbot.waitSignal(page.lens_shown, timeout=WAIT_MS):
        alt(qtbot, window, 5)
    assert np.array_equal(page.lens_image, expected_lens(window))
    first = page.lens_image
    alt(qtbot, window, 4)  # the Run page: another sweep, another quilt
    sweep(qtbot, window, 5.0)
    alt(qtbot, window, 5)  # back on the Quilt page, α not moved
    qtbot.waitUntil(lambda: page.lens_image is not None, timeout=WAIT_MS)
    assert np.array_equal(page.lens_image, expected_lens(window))
    assert not np.array_equal(page.lens_image, first)  # not the quilt before's
    # every view's picture is made once for the quilt; a step then only picks one
    n = window.model.layout.n_views
    qtbot.waitUntil(lambda: len(page.lens_cache) == n, timeout=WAIT_MS)
    page.lens_slider.setFocus()
    renders = page.lens_renders
    with qtbot.waitSignal(page.lens_shown, timeout=WAIT_MS):
        qtbot.keyClick(page.lens_slider, Qt.Key.Key_End)  # to the right edge of the cone
    assert page.lens_renders == renders + 1 and page._lens_worker is None  # no computation
    assert np.array_equal(page.lens_image, expected_lens(window))


# -- 5: the SHT plan's time is this machine's after a run --------------------------------------


def test_the_sht_plan_says_what_this_machine_took(qtbot, window):
    page = window.pages["sht"]
    alt(qtbot, window, 8)
    assert window.current_page() == "sht"

    def planned():
        idle = not page._timer.isActive() and page._obj_worker is None
        return idle and page.current_plan is not None

    page.source.setCurrentIndex(page.source.findData("three"))
    page.size.setValue(1.6)
    page.radius.setValue(5.0)
    qtbot.waitUntil(planned, timeout=WAIT_MS)
    assert "on this machine" not in page.plan_label.text()  # nothing measured yet
    estimate = page.current_plan.estimate.seconds
    with qtbot.waitSignal(
        page.finished, timeout=WAIT_MS, check_params_cb=lambda j, _o: j == "field"
    ):
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    factor = window.settings.get("sht/time_factor")
    assert factor > 0
    line = next(ln for ln in window.log_page.text.toPlainText().splitlines()
                if "SHT plan estimated" in ln)  # fmt: skip
    assert f"{estimate:.2f} s" in line
    page.radius.setValue(6.0)  # a new plan: its time as measured here
    qtbot.waitUntil(lambda: "on this machine" in page.plan_label.text(), timeout=WAIT_MS)
    shown = page.current_plan.estimate.seconds * factor
    assert f"about {shown:,.1f} s" in page.plan_label.text()


# -- 7 and 8: smaller things, and the window at 800 × 600 -----------------------------------


def test_nothing_discovered_is_a_warning_and_the_log_follows(qtbot, window, tmp_path, monkeypatch):
    import hol2lfd_qt.lgp.discovery as discovery

    monkeypatch.setattr(discovery, "default_drive_roots", lambda: [tmp_path / "none"])
    monkeypatch.setattr(discovery, "discover_devices", lambda *a, **k: [])
    for i in range(200):  # a long Log: the newest line must stay in view
        window.log(f"line {i}")
    disp = window.pages["display"]
    alt(qtbot, window, 6)
    with qtbot.waitSignal(window.model.events.status, timeout=WAIT_MS,
                          check_params_cb=lambda st: st.job == "discover" and st.state != "running"):  # fmt: skip
        qtbot.mouseClick(disp.discover_button, Qt.MouseButton.LeftButton)
    assert window.model.status.state == "idle"  # amber, not the green "done"
    assert "0 Looking Glass device(s) found" in window.status_text()
    bar = window.log_page.text.verticalScrollBar()
    assert bar.maximum() > 0 and bar.value() == bar.maximum()


def test_the_title_names_the_hologram_once(qtbot, window, pair128):
    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    assert window.windowTitle() == "hol2lfd — scene128"
    assert window.windowTitle().count("hol2lfd") == 1


def test_a_placeholder_is_not_zoomed_like_the_last_picture(qtbot):
    import numpy as np

    from hol2lfd_qt.gui.widgets import ImageView

    view = ImageView(placeholder="nothing yet")
    qtbot.addWidget(view)
    view.resize(300, 200)
    view.show()
    view.set_image(np.zeros((4000, 4000), np.uint8), fit=True)  # fitted: zoom ≈ 0.05
    assert view.zoom < 0.2
    view.set_image(None)
    assert view.zoom == 1.0  # the text at its own size


def test_at_800_by_600_the_display_page_shows_every_device_column(qtbot, window, monkeypatch):
    from PySide6.QtCore import QPoint, QPointF
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication

    window.resize(800, 600)
    alt(qtbot, window, 6)
    disp = window.pages["display"]
    qtbot.waitUntil(lambda: disp.width() <= 800, timeout=WAIT_MS)
    devices = disp.devices
    assert devices.header().length() <= devices.viewport().width() + 2 or (
        devices.width() > 700  # under the transport box: the whole width
    )
    assert disp._top.direction().name == "TopToBottom"
    # the calibration table lets the wheel scroll the page while it has no focus
    table = disp.calibration_text
    table.show_calibration(disp.chosen_model().calibration if disp.chosen_model() else
                           __import__("hol2lfd_qt.lgp.calibration", fromlist=["x"])
                           .Calibration.portrait_mock())  # fmt: skip
    pos = QPointF(table.viewport().rect().center())

    def wheel() -> None:
        ev = QWheelEvent(pos, table.viewport().mapToGlobal(pos), QPoint(0, 0), QPoint(0, -360),
                         Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                         Qt.ScrollPhase.NoScrollPhase, False)  # fmt: skip
        QApplication.sendEvent(table.viewport(), ev)

    qtbot.waitUntil(lambda: table.verticalScrollBar().maximum() > 0, timeout=5000)  # rows to scroll
    disp.setFocus()
    wheel()
    assert table.verticalScrollBar().value() == 0  # without focus the table did not scroll
    table.setFocus(Qt.FocusReason.MouseFocusReason)
    qtbot.waitUntil(table.hasFocus, timeout=2000)
    wheel()
    assert table.verticalScrollBar().value() > 0  # with focus (a click in it) it does


# -- 5: after a cancel, the page shows what is kept ---------------------------------------------


def test_a_cancelled_sweep_shows_the_last_complete_run(qtbot, window, pair128):
    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    run, params = window.pages["run"], window.pages["params"]
    sweep(qtbot, window, 2.0)  # 3 views, complete
    assert run.thumbs.count() == 3
    params.cols.setValue(8)
    params.rows.setValue(6)
    settle(qtbot, window)
    qtbot.waitUntil(lambda: params.ok, timeout=WAIT_MS)
    alt(qtbot, window, 4)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        run.view_done.connect(lambda _v: run.cancel() if run.views_received == 1 else None)
        qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    assert fin.args[0] == "cancelled"
    assert run.thumbs.count() == 3  # the complete run's views, not the partial one's
    assert run.summary.text().startswith("last complete run: 3 views")
    assert "Save views" in run.summary.text()
    assert len(window.model.result.views) == 3  # what Save views… writes


def test_a_cancelled_autofocus_keeps_the_last_complete_search(qtbot, window, pair128):
    real, imag, cfg = pair128
    load_with_enter(qtbot, window, real, imag, cfg)
    loaded(qtbot, window, (128, 128))
    prev = window.pages["preview"]
    alt(qtbot, window, 3)
    with qtbot.waitSignal(prev.focused, timeout=WAIT_MS) as found:
        qtbot.keyClick(window, Qt.Key.Key_F, Qt.KeyboardModifier.ControlModifier)
    z = found.args[0]
    qtbot.waitUntil(lambda: prev._focus_worker is None, timeout=WAIT_MS)
    cancelled = []
    prev.focus_progress.valueChanged.connect(
        lambda v: (cancelled.append(v), prev.cancel()) if v and not cancelled else None
    )
    with qtbot.waitSignal(prev.focus_finished, timeout=WAIT_MS) as fin:
        qtbot.keyClick(window, Qt.Key.Key_F, Qt.KeyboardModifier.ControlModifier)
    assert fin.args[0] == "cancelled"
    assert prev.focus_label.text().startswith("last complete search")
    assert f"{z * 1e3:.4f} mm" in prev.focus_label.text()
    assert prev.focus_progress.value() == 1000  # the bar of the search shown
    applied = []
    prev.distance_applied.connect(applied.append)
    qtbot.mouseClick(prev.apply_button, Qt.MouseButton.LeftButton)
    assert applied == [z]


def test_picking_nrsh_orthographic_shows_the_engine_it_runs_on(qtbot, window):
    params = window.pages["params"]
    alt(qtbot, window, 2)
    assert params.engine.currentData() == "fast"
    i = params.view.findData("nrsh-orthographic")
    params.view.setCurrentIndex(i)
    params.view.activated.emit(i)  # what a click on the entry emits
    assert params.engine.currentData() == "reference"
    assert params.params().engine == "reference"


def test_the_page_says_when_the_persons_views_win_over_the_models(qtbot, window):
    params, disp = window.pages["params"], window.pages["display"]
    alt(qtbot, window, 2)
    type_into(qtbot, params.cols.lineEdit(), "8")  # set by hand: the person's
    type_into(qtbot, params.theta_max.lineEdit(), "15")
    i = disp.model_combo.findData("go")
    disp.model_combo.setCurrentIndex(i)  # the Go picked on the Display page
    text = params.device_label.text()
    assert text.startswith("Go") and "kept (set by hand)" in text
    assert params.cols.value() == 8  # still the person's


def test_sht_maps_of_other_fields_are_marked_out_of_date(qtbot, window):
    page = window.pages["sht"]
    alt(qtbot, window, 8)

    def planned():
        idle = not page._timer.isActive() and page._obj_worker is None
        return idle and page.current_plan is not None

    page.source.setCurrentIndex(page.source.findData("three"))
    page.size.setValue(1.6)
    page.radius.setValue(5.0)
    qtbot.waitUntil(planned, timeout=WAIT_MS)
    with qtbot.waitSignal(
        page.finished, timeout=WAIT_MS, check_params_cb=lambda j, _o: j == "field"
    ):
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    assert "out of date" not in page.field_info.text()
    type_into(qtbot, page.radius.lineEdit(), "6")
    assert "out of date" in page.field_info.text()


def test_a_preset_load_shows_no_zero_percent(qtbot, window, pair128, presets_dir, preset_factory):
    preset_factory(presets_dir, "small", pair128, size=128, cols=2, rows=1)
    seen = []
    window.model.events.status.connect(lambda st: seen.append(st.text()))
    choose_preset(qtbot, window, "small")
    loaded(qtbot, window, (128, 128))
    preset_lines = [t for t in seen if t.startswith("preset: loading")]
    assert preset_lines and not any("(0 %)" in t for t in preset_lines)
