"""The main window driven through its widgets (pytest-qt, offscreen).

Small synthetic holograms (the dice scene at 128² / 256², geometry scaled with the size) are
written as EXR pairs into temporary folders and loaded through the input widgets.
"""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt, QTimer
from tests.gui.helpers import WAIT_MS, batch_page, load_ok, load_pair, set_sweep, wait_valid

pytestmark = pytest.mark.gui


# -- input --------------------------------------------------------------------------------


def test_loading_pair_fills_dataset_card(qtbot, window, pair128):
    real, imag, cfg = pair128
    load_ok(qtbot, window, pair128)
    card = window.pages["input"].card_labels
    assert card["Size"].text().startswith("128 × 128 px, 3 channel")
    assert card["Pitch"].text() == "0.4 µm"
    assert card["Wavelengths"].text() == "640, 532, 473 nm"
    # memory: 128² × 3 channels × 8 bytes = 384 KiB for the field
    assert "field 384.0 KiB" in card["Memory"].text()
    assert window.model.hologram.shape == (128, 128)
    # the pair is remembered as a recent file
    recent = window.pages["input"].recent_combo
    assert any(
        recent.itemData(i) and recent.itemData(i)["real"] == str(real)
        for i in range(recent.count())
    )


def test_mismatched_and_corrupt_pairs_show_errors_and_window_stays_usable(
    qtbot, window, pair128, tmp_path, pair_factory
):
    page = window.pages["input"]
    small = pair_factory(tmp_path, 64, "small")
    real128, _, cfg = pair128
    load_pair(qtbot, window, real128, small[1], cfg)
    qtbot.waitUntil(
        lambda: page.status.property("kind") == "error" and page.load_button.isEnabled(),
        timeout=WAIT_MS,
    )
    assert "differ in size" in page.status.text()
    assert window.model.hologram is None

    corrupt = tmp_path / "corrupt_real.exr"
    corrupt.write_bytes(b"\x76\x2f\x31\x01" + b"garbage" * 50)  # EXR magic, broken header
    load_pair(qtbot, window, corrupt, small[1], cfg)
    qtbot.waitUntil(
        lambda: page.load_button.isEnabled() and str(corrupt) in page.status.text(), timeout=WAIT_MS
    )
    assert page.status.property("kind") == "error"
    assert window.model.hologram is None
    assert any(where == "load" for where, _ in window.errors)
    assert str(corrupt) in window.log_page.text.toPlainText()

    # still usable: a good pair loads afterwards
    load_ok(qtbot, window, pair128)
    assert page.status.property("kind") == "info"


# -- parameters ---------------------------------------------------------------------------


def test_angles_beyond_limit_mark_views_and_disable_run(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    params, run = window.pages["params"], window.pages["run"]
    window.tabs.setCurrentWidget(params)
    set_sweep(qtbot, window, cols=4, rows=2, theta=20)
    wait_valid(qtbot, window, True)
    assert run.run_button.isEnabled()
    n_ok = len(params.footprints._overlays)
    assert n_ok == 8  # one footprint per view

    params.theta_max.setValue(60)  # far beyond what fits
    wait_valid(qtbot, window, False)
    assert not run.run_button.isEnabled()
    assert not window.run_action.isEnabled()
    check = window.model.check
    bad = [v.index for v in check.views if not v.valid]
    assert bad and bad[-1] == 7  # the last (most positive θ) views fail
    assert "fall outside" in params.status.text()
    red = [it for it in params.footprints._overlays if it.pen().color().name() == "#ee3333"]
    assert len(red) == len(bad)
    assert params.fix_button.isVisible()

    # skipping makes it runnable again ...
    qtbot.mouseClick(params.skip, Qt.MouseButton.LeftButton)
    wait_valid(qtbot, window, True)
    assert run.run_button.isEnabled()
    qtbot.mouseClick(params.skip, Qt.MouseButton.LeftButton)
    wait_valid(qtbot, window, False)
    # ... and so does the offered largest valid angle
    qtbot.mouseClick(params.fix_button, Qt.MouseButton.LeftButton)
    wait_valid(qtbot, window, True)
    assert params.theta_max.value() <= check.max_angle_deg + 1e-9
    assert all(v.valid for v in window.model.check.views)
    assert run.run_button.isEnabled()


# -- preview ------------------------------------------------------------------------------


def test_preview_renders_and_changes_with_angle(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=4, rows=2, theta=15)
    wait_valid(qtbot, window, True)
    prev = window.pages["preview"]
    window.tabs.setCurrentWidget(prev)
    qtbot.waitUntil(lambda: prev.view.has_image, timeout=WAIT_MS)
    qtbot.waitUntil(lambda: prev._worker is None, timeout=WAIT_MS)
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS) as first:
        prev.slider.setValue(prev.slider.minimum())
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS) as second:
        prev.slider.setValue(prev.slider.maximum())
    a, b = first.args[0], second.args[0]
    assert a.shape == b.shape
    # different apertures see different parts of the scene
    assert np.abs(a.astype(np.float64) - b).mean() > 0.01
    assert "θ = 15.0°" in prev.status.text()
    assert a.shape[2] == 3
    # while the slider is held down the preview is coarse (fewer output samples)
    if True:  # the fast engine always ships: held down, the preview is coarse
        prev.slider.setSliderDown(True)
        with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS) as coarse:
            prev.slider.setValue(0)
        assert coarse.args[0].shape[0] < a.shape[0]
        assert "coarse" in prev.status.text()
        with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS) as fine:
            prev.slider.setSliderDown(False)  # released: the full-resolution view
        assert fine.args[0].shape == a.shape
        qtbot.waitUntil(lambda: prev._worker is None, timeout=WAIT_MS)
    # one colour: the red channel alone, rendered at 640 nm only
    params = window.pages["params"]
    params.colour.setCurrentIndex(params.colour.findData("R"))
    wait_valid(qtbot, window, True)
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS) as red:
        prev.slider.setValue(prev.slider.minimum())
    assert red.args[0].shape[2] == 1
    holo_r, cfg_r = window.model.colour_inputs()
    assert holo_r.wavelengths == (640e-9,) and cfg_r.wlen == (640e-9,)
    zoom = prev.view.zoom
    from PySide6.QtCore import QPoint, QPointF
    from PySide6.QtGui import QWheelEvent

    ev = QWheelEvent(
        QPointF(50, 50),
        QPointF(50, 50),
        QPoint(0, 0),
        QPoint(0, 120),
        Qt.MouseButton.NoButton,
        Qt.KeyboardModifier.NoModifier,
        Qt.ScrollPhase.NoScrollPhase,
        False,
    )
    prev.view.wheelEvent(ev)
    assert prev.view.zoom > zoom


def test_autofocus_finds_a_plane_of_the_scene(qtbot, window, pair128):
    pytest.importorskip("hol2lfd_qt.optics.focus")
    from hol2lfd_qt.synth.demo import demo_geometry

    load_ok(qtbot, window, pair128)
    z = demo_geometry(128)["distance_m"]  # the scene: planes at 0.8 z, 1.0 z, 1.25 z
    params = window.pages["params"]
    params.distance.setValue(1.3 * z * 1e3)  # start out of focus, behind the table
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    prev = window.pages["preview"]
    window.tabs.setCurrentWidget(prev)
    assert prev.focus_button.isEnabled()
    with qtbot.waitSignal(prev.focused, timeout=WAIT_MS) as found:
        qtbot.mouseClick(prev.focus_button, Qt.MouseButton.LeftButton)
    best = found.args[0]
    # searched 0.65 z … 1.95 z; the sharpest distance lies within the scene's depth range
    assert 0.75 * z < best < 1.3 * z
    assert "sharpest at z" in prev.status.text()
    qtbot.mouseClick(prev.apply_button, Qt.MouseButton.LeftButton)  # Apply puts it in the sweep
    assert params.distance.value() == pytest.approx(best * 1e3, abs=1e-5)

    # zoomed on the red die (the front plane, 0.8 z: columns 0.22–0.44, rows 0.53–0.75 of
    # the picture) autofocus finds that plane
    qtbot.waitUntil(lambda: prev._worker is None and prev.view.has_image, timeout=WAIT_MS)
    prev.view.zoom_to(0.24, 0.56, 0.42, 0.73)
    roi = prev.view.visible_fraction()
    assert roi is not None and roi[0] < 0.3 and roi[2] > 0.36
    with qtbot.waitSignal(prev.focused, timeout=WAIT_MS) as front:
        qtbot.mouseClick(prev.focus_button, Qt.MouseButton.LeftButton)
    assert front.args[0] == pytest.approx(0.8 * z, rel=0.06)


# -- run: event loop alive, cancel leaves no quilt -----------------------------------------


def test_sweep_keeps_event_loop_running_and_cancel_stops_it(
    qtbot, window, pair256, monkeypatch, after_cancel
):
    import hol2lfd_qt.gui.pages.run as run_module

    monkeypatch.setattr(run_module, "run_recipe", after_cancel.wrap(run_module.run_recipe))
    load_ok(qtbot, window, pair256)
    set_sweep(qtbot, window, cols=8, rows=6, theta=20)
    wait_valid(qtbot, window, True)
    run = window.pages["run"]
    window.tabs.setCurrentWidget(run)
    ticks = []
    timer = QTimer()
    timer.setInterval(5)
    timer.timeout.connect(lambda: ticks.append(run.views_received))
    timer.start()
    with qtbot.waitSignal(run.view_done, timeout=WAIT_MS):
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    assert run.cancel_button.isEnabled()
    assert len(ticks) > 0  # the GUI thread ran while the first view was computed
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        qtbot.keyClick(window, Qt.Key.Key_Escape)  # the Cancel shortcut
    timer.stop()
    assert fin.args[0] == "cancelled"
    # at most the view that was finishing when Cancel was clicked (generous bound)
    assert after_cancel.payloads <= 1
    assert run.views_received < 48
    assert window.model.quilt is None and window.model.result is None
    assert not window.pages["quilt"].view.has_image
    assert "cancelled" in run.status.text()
    assert run.run_button.isEnabled()


# -- full sweep → quilt → mock device ------------------------------------------------------


def test_full_sweep_makes_quilt_and_send_delivers_it_to_mock(qtbot, window, pair128, tmp_path):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=4, rows=2, theta=15)
    wait_valid(qtbot, window, True)
    run, quilt_page, disp = (window.pages[k] for k in ("run", "quilt", "display"))
    window.tabs.setCurrentWidget(run)
    with qtbot.waitSignal(run.quilt_ready, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    assert run.thumbs.count() == 8
    # double-clicking a thumbnail opens that view in the preview
    prev = window.pages["preview"]
    qtbot.waitUntil(
        lambda: run.thumbs.visualItemRect(run.thumbs.item(7)).isValid(), timeout=WAIT_MS
    )  # the icon view lays its items out lazily
    rect = run.thumbs.visualItemRect(run.thumbs.item(7))
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS):
        # a real double click: press/release, then the double-click press/release
        qtbot.mouseClick(run.thumbs.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
        qtbot.mouseDClick(run.thumbs.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert window.tabs.currentWidget() is prev
    assert prev.angle_deg()[0] == pytest.approx(15.0)
    window.tabs.setCurrentWidget(run)
    quilt = window.model.quilt
    lay = window.model.layout
    assert (lay.cols, lay.rows) == (4, 2)
    assert quilt.shape == (lay.height, lay.width, 3)
    assert quilt_page.view.has_image and quilt_page.view.image_shape == quilt.shape[:2]
    assert quilt_page.save_button.isEnabled()

    # look around: the virtual lens view appears for the slider's angle
    window.tabs.setCurrentWidget(quilt_page)
    with qtbot.waitSignal(quilt_page.lens_shown, timeout=WAIT_MS):
        quilt_page.lens_slider.setValue(50)
    assert quilt_page.lens_view.has_image

    # save with the naming convention
    name = quilt_page.default_filename()
    assert name.endswith("_qs4x2a0.75.png")
    with qtbot.waitSignal(quilt_page.saved, timeout=WAIT_MS) as sv:
        quilt_page.save_to(tmp_path / name)
    from pathlib import Path

    saved = Path(sv.args[0])
    assert saved == tmp_path / name and saved.exists()
    from hol2lfd_qt.quilt import load_quilt

    back, back_layout, _ = load_quilt(saved)
    np.testing.assert_array_equal(back, quilt)
    assert back_layout == lay

    # the views as NRSH-named PNGs + views.json
    with qtbot.waitSignal(run.views_written, timeout=WAIT_MS) as vw:
        run.write_views(tmp_path / "views")
    import json

    doc = json.loads(Path(vw.args[0]).read_text())
    assert [v["index"] for v in doc["views"]] == list(range(8))
    assert all((tmp_path / "views" / v["file"]).exists() for v in doc["views"])

    # the mock device, started in-process, receives exactly this quilt
    window.tabs.setCurrentWidget(disp)
    qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)
    assert disp.mock is not None
    with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
        qtbot.mouseClick(disp.connect_button, Qt.MouseButton.LeftButton)
    assert disp.devices.topLevelItemCount() == 1
    assert "52.5818" in disp.calibration_text.toPlainText()  # the Portrait's pitch
    assert disp.send_button.isEnabled()
    with qtbot.waitSignal(disp.sent, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_E, Qt.KeyboardModifier.ControlModifier)  # Send
    shown = disp.mock.shown
    assert len(shown) == 1
    settings = shown[0].args["quilt"]["settings"]
    assert (settings["vx"], settings["vy"], settings["vtotal"]) == (4, 2, 8)
    assert settings["aspect"] == pytest.approx(0.75)
    assert shown[0].bin == saved.read_bytes()  # the saved file's exact bytes
    np.testing.assert_array_equal(shown[0].image, quilt)
    qtbot.mouseClick(disp.hide_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: disp.mock.received[-1].verb in ("hide", "wipe"), timeout=WAIT_MS)
    qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)  # stop it
    assert disp.mock is None


# -- batch --------------------------------------------------------------------------------


def test_batch_of_two_presets_runs_to_completion(
    qtbot, pair128, presets_dir, tmp_path, preset_factory
):
    preset_factory(presets_dir, "alpha", pair128, size=128, cols=2, rows=1, theta=10)
    preset_factory(presets_dir, "beta", pair128, size=128, cols=3, rows=1, theta=5)
    from hol2lfd_qt.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    win.show()
    page = win.pages["batch"]
    win.tabs.setCurrentWidget(page)
    out = tmp_path / "batch-out"
    page.out_dir.clear()
    qtbot.keyClicks(page.out_dir, str(out))
    for name in ("alpha", "beta"):
        page.preset_combo.setCurrentIndex(page.preset_combo.findText(name))
        qtbot.mouseClick(page.add_button, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda n=name: any(j["job"].name == n for j in page.jobs), timeout=WAIT_MS)
    assert page.table.rowCount() == 2
    qtbot.waitUntil(page.run_button.isEnabled, timeout=WAIT_MS)
    with qtbot.waitSignal(page.finished, timeout=120_000) as fin:
        qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    assert fin.args[0] == "result"
    assert [j["state"] for j in page.jobs] == ["rendered", "rendered"]
    for row, (name, n) in enumerate((("alpha", 2), ("beta", 3))):
        assert page.table.item(row, 1).text() == "rendered"
        assert page.table.cellWidget(row, 2).value() == 1000
        result = page.table.item(row, 3).text()
        assert result.endswith(f"{name}_qs{n}x1a1.png"), result
        from pathlib import Path

        assert Path(result).exists()
    assert page.report.summary()["views_rendered"] == 5
    win.close()


# -- settings and log ---------------------------------------------------------------------


def test_settings_persist_between_windows(qtbot, pair128, isolated_settings):
    from hol2lfd_qt.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    win.show()
    load_ok(qtbot, win, pair128)
    win.pages["params"].theta_max.setValue(12.5)
    win.pages["params"].cols.setValue(5)
    win.resize(1100, 700)
    win.close()
    assert isolated_settings.exists()

    again = MainWindow()
    qtbot.addWidget(again)
    assert again.pages["params"].theta_max.value() == 12.5
    assert again.pages["params"].cols.value() == 5
    assert again.settings.geometry() is not None  # (offscreen clips sizes to its screen)
    recent = again.pages["input"].recent_combo
    assert recent.count() == 2 and recent.itemData(1)["real"] == str(pair128[0])
    again.close()


def test_log_is_copyable(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    page = window.pages["log"]
    qtbot.mouseClick(page.copy_button, Qt.MouseButton.LeftButton)
    from PySide6.QtWidgets import QApplication

    text = QApplication.clipboard().text()
    assert "loaded Hologram('scene128'" in text


# -- robustness ---------------------------------------------------------------------------


def test_dropping_a_pair_on_a_field_fills_both(qtbot, window, pair128):
    from PySide6.QtCore import QMimeData, QPointF, QUrl
    from PySide6.QtGui import QDropEvent

    real, imag, _ = pair128
    page = window.pages["input"]
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(imag)), QUrl.fromLocalFile(str(real))])
    ev = QDropEvent(
        QPointF(5, 5),
        Qt.DropAction.CopyAction,
        mime,
        Qt.MouseButton.LeftButton,
        Qt.KeyboardModifier.NoModifier,
    )
    # QApplication only routes Drop events during a real drag; deliver it to the widget's
    # own drop handler, as the drag manager would
    page.real_field.dropEvent(ev)
    assert ev.isAccepted()
    assert page.real_field.text() == str(real)
    assert page.imag_field.text() == str(imag)
    # the card already shows the header facts before loading
    assert page.card_labels["Size"].text().startswith("128 × 128 px")


def test_sweep_error_is_shown_and_leaves_no_quilt(qtbot, window, pair128, monkeypatch):
    import hol2lfd_qt.optics.sweep as sweep_mod
    from hol2lfd_qt.errors import ParameterError

    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    real_run = sweep_mod.run_sweep

    def failing(hologram, config, params, **kw):  # whatever keywords the pipeline passes
        gen = real_run(hologram, config, params, **kw)
        for ev in gen:
            yield ev
            if ev.stage == "view":
                raise ParameterError("simulated failure after one view", field="engine")

    monkeypatch.setattr(sweep_mod, "run_sweep", failing)
    run = window.pages["run"]
    window.tabs.setCurrentWidget(run)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    assert fin.args[0] == "error"
    assert "simulated failure after one view" in run.status.text()
    assert run.status.property("kind") == "error"
    assert "simulated failure" in window.log_page.text.toPlainText()
    assert window.model.quilt is None and window.model.result is None
    assert run.run_button.isEnabled()


def test_connecting_to_a_missing_service_reports_it(qtbot, window):
    disp = window.pages["display"]
    disp.transport.setCurrentIndex(0)  # HoloPlay Service over NNG
    disp.address.clear()
    qtbot.keyClicks(disp.address, "ipc:///tmp/h2l-no-such-service.ipc")
    qtbot.mouseClick(disp.connect_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: disp.status.property("kind") == "error", timeout=WAIT_MS)
    assert "connect" in disp.status.text()
    assert disp.display is None
    assert not disp.send_button.isEnabled()
    assert disp.connect_button.isEnabled()


def test_skipping_out_of_bounds_views_leaves_black_tiles(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    params, run = window.pages["params"], window.pages["run"]
    window.tabs.setCurrentWidget(params)
    set_sweep(qtbot, window, cols=4, rows=1, theta=20)
    params.theta_max.setValue(70)  # the last views cannot fit
    wait_valid(qtbot, window, False)
    qtbot.mouseClick(params.skip, Qt.MouseButton.LeftButton)
    wait_valid(qtbot, window, True)
    bad = [v.index for v in window.model.check.views if not v.valid]
    assert bad and len(bad) < 4
    window.tabs.setCurrentWidget(run)
    with qtbot.waitSignal(run.quilt_ready, timeout=WAIT_MS):
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    assert window.model.result.skipped == bad
    from hol2lfd_qt.quilt import split

    tiles = split(window.model.quilt, window.model.layout)
    for i, tile in enumerate(tiles):
        assert (tile.max() == 0) == (i in bad), i

    # re-assembling at another size keeps the views in their tiles
    quilt_page = window.pages["quilt"]
    window.tabs.setCurrentWidget(quilt_page)
    quilt_page.width_spin.setValue(4 * 105)
    quilt_page.height_spin.setValue(140)
    with qtbot.waitSignal(quilt_page.reassembled, timeout=WAIT_MS):
        qtbot.mouseClick(quilt_page.reassemble_button, Qt.MouseButton.LeftButton)
    assert window.model.quilt.shape == (140, 420, 3)
    assert quilt_page.default_filename().endswith("_qs4x1a0.75.png")


def test_discover_lists_a_calibration_drive_and_the_lens_uses_it(
    qtbot, window, tmp_path, monkeypatch
):
    import hol2lfd_qt.lgp.discovery as discovery
    from hol2lfd_qt.lgp.calibration import Calibration
    from hol2lfd_qt.lgp.mock import make_fake_calibration_drive

    cal = Calibration.portrait_mock().replace(center=0.25, serial="LKG-PORT-TEST")
    make_fake_calibration_drive(tmp_path / "media", cal, label="LKG-TEST")
    monkeypatch.setattr(discovery, "default_drive_roots", lambda: [tmp_path / "media"])
    disp = window.pages["display"]
    window.tabs.setCurrentWidget(disp)
    qtbot.mouseClick(disp.discover_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: disp.devices.topLevelItemCount() == 1, timeout=WAIT_MS)
    item = disp.devices.topLevelItem(0)
    assert item.text(0) == "LKG-TEST" and item.text(1) == "ok" and item.text(3) == "drive"
    assert "center: 0.25" in disp.calibration_text.toPlainText()
    assert "1 Looking Glass device(s) found" in disp.status.text()
    used = window.pages["quilt"].calibration()
    assert (used.center, used.serial) == (0.25, "LKG-PORT-TEST")


def test_batch_cancel_stops_the_jobs(qtbot, pair256, presets_dir, tmp_path, preset_factory):
    preset_factory(presets_dir, "long", pair256, size=256, cols=8, rows=8, theta=20)
    win, page = batch_page(qtbot, "long", tmp_path / "out")
    qtbot.mouseClick(page.run_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: page.jobs[0]["state"] == "running", timeout=WAIT_MS)
    with qtbot.waitSignal(page.finished, timeout=120_000):
        qtbot.mouseClick(page.cancel_button, Qt.MouseButton.LeftButton)
    assert page.jobs[0]["state"] == "cancelled"
    assert page.table.item(0, 1).text() == "cancelled"
    assert not list((tmp_path / "out").glob("**/*_qs*.png"))  # no quilt of a cancelled job
    assert page.run_button.isEnabled()
    win.close()
