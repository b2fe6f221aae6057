"""The data folder: where presets find their files (issue 14, finding 3).

Before: choosing a preset whose EXR files were not beside it failed, left the demo loaded
with that preset's sweep applied, and the dataset card mixed both; there was no way to
point the window at the folder of the real files (Input or Batch page).
"""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import WAIT_MS, load_ok, type_path

pytestmark = pytest.mark.gui


def choose_preset(qtbot, win, name) -> None:
    page = win.pages["input"]
    page.refresh_presets()
    i = page.preset_combo.findText(name)
    assert i >= 0, name
    page.preset_combo.setCurrentIndex(i)
    page.preset_combo.activated.emit(i)  # what a click on the entry emits


def test_missing_files_are_named_and_nothing_else_changes(
    qtbot, window, pair128, pair256, presets_dir, preset_factory
):
    preset_factory(presets_dir, "far", pair256, size=256, cols=7, rows=1, theta=3, data_dir=False)
    load_ok(qtbot, window, pair128)  # what was there before
    params = window.pages["params"]
    before = (window.model.hologram, params.cols.value(), params.theta_max.value())
    card = {k: lab.text() for k, lab in window.pages["input"].card_labels.items()}
    n_errors = len(window.errors)

    choose_preset(qtbot, window, "far")
    qtbot.waitUntil(lambda: len(window.errors) > n_errors, timeout=WAIT_MS)
    where, err = window.errors[-1]
    text = str(err)
    assert "scene256_real.exr" in text and "scene256_imag.exr" in text
    assert str(presets_dir) in text  # where it looked
    assert "data folder" in text  # and what to do
    # nothing else changed: same hologram, no sweep applied, same card, no preset chosen
    assert (window.model.hologram, params.cols.value(), params.theta_max.value()) == before
    assert {k: lab.text() for k, lab in window.pages["input"].card_labels.items()} == card
    assert window.model.preset is None
    assert window.pages["input"].preset_combo.currentText() == "(no preset)"
    # the error is in the Log with its time, and in the status bar
    assert "scene256_real.exr" in window.pages["log"].text.toPlainText()
    assert window.model.status.state == "error"


def test_data_folder_field_finds_the_files_and_is_remembered(
    qtbot, pair256, presets_dir, preset_factory, isolated_settings
):
    from hol2lfd_qt.gui.main_window import MainWindow

    preset_factory(presets_dir, "far", pair256, size=256, cols=7, rows=1, theta=3, data_dir=False)
    win = MainWindow()
    qtbot.addWidget(win)
    win.show()
    page = win.pages["input"]
    type_path(qtbot, page.data_dir_field, pair256[0].parent)
    assert win.model.data_dir == pair256[0].parent
    # the Batch page shows the same folder
    assert win.pages["batch"].data_dir_field.text() == str(pair256[0].parent)
    choose_preset(qtbot, win, "far")
    qtbot.waitUntil(lambda: win.model.hologram is not None, timeout=WAIT_MS)
    assert win.model.preset.name == "far"
    qtbot.waitUntil(lambda: not win.pool.running, timeout=WAIT_MS)
    assert not win.model.running  # the preset job ended too: the status bar is not stuck
    assert win.status_text().startswith("load: loaded")
    assert win.pages["params"].cols.value() == 7
    assert page.real_field.text() == str(pair256[0])
    win.close()

    again = MainWindow()
    qtbot.addWidget(again)
    assert again.model.data_dir == pair256[0].parent
    assert again.pages["input"].data_dir_field.text() == str(pair256[0].parent)
    again.close()


def test_data_dir_argument_and_environment(
    qtbot, pair256, presets_dir, preset_factory, monkeypatch
):
    from hol2lfd_qt.cli import build_parser
    from hol2lfd_qt.gui.main_window import MainWindow

    args = build_parser().parse_args(["gui", "--data-dir", str(pair256[0].parent)])
    assert args.data_dir == str(pair256[0].parent)
    preset_factory(presets_dir, "far", pair256, size=256, cols=7, rows=1, theta=3, data_dir=False)
    win = MainWindow(data_dir=args.data_dir)  # what run_gui passes on
    qtbot.addWidget(win)
    win.show()
    assert win.pages["input"].data_dir_field.text() == str(pair256[0].parent)
    win.close()

    # no folder chosen, but HOL2LFD_DATA_DIR names it
    monkeypatch.setenv("HOL2LFD_DATA_DIR", str(pair256[0].parent))
    env = MainWindow()
    qtbot.addWidget(env)
    env.show()
    env.pages["input"].data_dir_field.edit.clear()
    env.model.set_data_dir(None)
    choose_preset(qtbot, env, "far")
    qtbot.waitUntil(lambda: env.model.hologram is not None, timeout=WAIT_MS)
    assert env.model.preset.name == "far"
    env.close()


def test_batch_page_uses_the_data_folder(
    qtbot, window, pair128, presets_dir, preset_factory, tmp_path
):
    preset_factory(presets_dir, "far", pair128, size=128, cols=2, rows=1, data_dir=False)
    page = window.pages["batch"]
    window.show_page("batch")
    page._fill_presets()
    page.preset_combo.setCurrentIndex(page.preset_combo.findText("far"))
    n_errors = len(window.errors)
    qtbot.mouseClick(page.add_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(window.errors) > n_errors, timeout=WAIT_MS)
    assert "scene128_real.exr" in str(window.errors[-1][1])
    assert page.jobs == []  # nothing queued
    type_path(qtbot, page.data_dir_field, pair128[0].parent)
    assert window.model.data_dir == pair128[0].parent
    assert window.pages["input"].data_dir_field.text() == str(pair128[0].parent)
    qtbot.mouseClick(page.add_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(page.jobs) == 1, timeout=WAIT_MS)
    assert page.jobs[0]["job"].real == pair128[0]
