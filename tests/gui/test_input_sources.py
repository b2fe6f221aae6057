"""The Input page takes every hologram file (issue 22, item 1), driven as a person does:
a MATLAB v7.3 file written by hdf5storage (an independent writer) chosen with Ctrl+O and
by dropping it, its dataset card, its variable chooser, a Run and a Preview on it; a .npy
file dropped; every preset in the list, the single-file CTC presets loading without a
traceback."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog

pytestmark = pytest.mark.gui

WAIT_MS = 60_000


@pytest.fixture(scope="module")
def mat73(tmp_path_factory, pair128):
    """The 128² scene as a v7.3 .mat (hdf5storage, MATLAB-compatible) with two arrays."""
    hdf5storage = pytest.importorskip("hdf5storage")
    from hol2lfd_qt.io.exr import read_pair

    real, imag, cfg = pair128
    field = read_pair(real, imag).field.astype(np.complex64)
    path = tmp_path_factory.mktemp("mat") / "scene128.mat"
    hdf5storage.savemat(
        str(path),
        {"H": field, "mask": np.ones((8, 8), np.float32)},
        format="7.3",
        matlab_compatible=True,
    )
    return path, cfg, field


def card(page, key) -> str:
    return page.card_labels[key].text()


def test_a_v73_mat_file_by_ctrl_o_shows_its_card_and_runs(qtbot, window, mat73, monkeypatch):
    path, cfg, field = mat73
    page = window.pages["input"]
    monkeypatch.setattr(
        QFileDialog, "getOpenFileName", staticmethod(lambda *a, **k: (str(path), ""))
    )
    qtbot.keyClick(window, Qt.Key.Key_O, Qt.KeyboardModifier.ControlModifier)
    assert page.real_field.text() == str(path) and page.imag_field.text() == ""
    assert card(page, "Format").startswith("mat-v7.3")
    assert card(page, "Variable") == "H"
    assert card(page, "Size").startswith("128 × 128 px, 3 channel")
    assert "from the config" in card(page, "Format")  # the file has no pitch
    # the variable chooser offers the file's arrays
    items = [page.variable_combo.itemText(i) for i in range(page.variable_combo.count())]
    assert "H" in items and "mask" in items and page.variable_combo.isEnabled()
    page.config_field.set_text(str(cfg))
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    holo = window.model.hologram
    assert holo.shape == (128, 128)
    np.testing.assert_array_equal(holo.field, field)
    recipe = window.model.recipe()
    assert recipe.hologram_files() == (path,) and recipe.imag is None
    # Preview and Run on it
    prev = window.pages["preview"]
    with qtbot.waitSignal(prev.rendered, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_3, Qt.KeyboardModifier.AltModifier)
    params, run = window.pages["params"], window.pages["run"]
    params.cols.setValue(2)
    params.rows.setValue(1)
    params.theta_min.setValue(-3)
    params.theta_max.setValue(3)
    qtbot.waitUntil(lambda: not params._timer.isActive() and params.ok, timeout=WAIT_MS)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    assert window.model.quilt is not None
    assert window.model.result is not None and len(window.model.result.views) == 2


def test_choosing_the_other_variable_reopens_the_file(qtbot, window, mat73, drop):
    path, _cfg, _ = mat73
    page = window.pages["input"]
    drop(page.real_field, [path])
    assert card(page, "Variable") == "H"
    i = page.variable_combo.findText("mask")
    page.variable_combo.setCurrentIndex(i)
    page.variable_combo.activated.emit(i)  # what a click on the entry emits
    assert card(page, "Variable") == "mask"
    assert card(page, "Size").startswith("8 × 8 px")
    # the family chooser overrides the loader rules' tag
    assert card(page, "Family") != "interfere"
    j = page.family_combo.findData("interfere")
    page.family_combo.setCurrentIndex(j)
    page.family_combo.activated.emit(j)
    assert card(page, "Family") == "interfere"
    # … and the hologram loaded with it carries that tag and that variable
    page.config_field.set_text("")  # no config: 1 channel, 1 wavelength (the scene's has 3)
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(
        lambda: window.model.hologram is not None or bool(window.errors), timeout=WAIT_MS
    )
    assert not window.errors, window.errors
    assert window.model.hologram.family == "interfere" and window.model.hologram.shape == (8, 8)
    r = window.model.recipe()
    assert (r.variable, r.family) == ("mask", "interfere")
    # the recent list remembers them: another file, then the entry chosen from the list
    recent = page.recent_combo
    assert "[variable mask, family interfere]" in recent.itemText(1)
    drop(page.real_field, [path])  # the file again, with its own variable and family
    assert (page.variable(), page.family()) == ("", "")
    before = window.model.hologram
    recent.setCurrentIndex(1)
    recent.activated.emit(1)  # what a click on the entry emits
    assert (page.variable(), page.family()) == ("mask", "interfere")
    assert card(page, "Variable") == "mask"
    qtbot.waitUntil(
        lambda: window.model.hologram is not before or bool(window.errors), timeout=WAIT_MS
    )
    assert not window.errors, window.errors
    h = window.model.hologram
    assert h.family == "interfere" and h.shape == (8, 8)


def test_a_dropped_npy_file_and_a_dropped_exr_half(qtbot, window, tmp_path, pair128, drop):
    real, imag, _cfg = pair128
    page = window.pages["input"]
    npy = tmp_path / "field.npy"
    np.save(npy, np.ones((16, 24), np.complex64))
    drop(page.imag_field, [npy])
    assert page.real_field.text() == str(npy) and page.imag_field.text() == ""
    assert card(page, "Format").startswith("npy")
    assert card(page, "Size").startswith("24 × 16 px")
    drop(page.real_field, [imag])  # one half of a pair: the partner is found by name
    assert (page.real_field.text(), page.imag_field.text()) == (str(real), str(imag))
    assert card(page, "Format") == "exr-pair"
    bad = tmp_path / "notes.txt"
    bad.write_text("x")
    n = len(window.errors)
    drop(page.real_field, [bad])
    assert len(window.errors) == n + 1 and "unsupported file type" in window.status_text()


def test_every_preset_is_listed_and_single_file_ctc_presets_load_cleanly(
    qtbot, window, tmp_path, monkeypatch
):
    from hol2lfd_qt.app.presets import list_presets, load_preset

    monkeypatch.delenv("HOL2LFD_PRESETS_DIR")  # the shipped presets
    page = window.pages["input"]
    page.refresh_presets()
    listed = {page.preset_combo.itemText(i) for i in range(page.preset_combo.count())}
    shipped = list_presets()
    assert {p.stem for p in shipped} <= listed
    single = [p for p in shipped if len(load_preset(p).hologram_files(tmp_path)) == 1]
    assert len(single) >= 19
    page.data_dir_field.set_text(str(tmp_path))  # an empty data folder
    for p in single[:3]:
        n = len(window.errors)
        page.select_preset(p.stem)
        qtbot.waitUntil(lambda n=n: len(window.errors) > n, timeout=WAIT_MS)
        err = window.errors[-1][1]
        assert "not found in" in str(err) and "\n" not in str(err)
        assert page.preset_combo.currentText() == "(no preset)"


def _single_file_preset(folder, name, mat, cfg, size):
    from hol2lfd_qt.synth import scaled_distance

    text = f"""format = 1
name = "{name}"
description = "single-file test preset"
data_dir = "{mat.parent}"
[dataset]
name = "{name}"
file = "{mat.name}"
variable = "H"
family = "bcom32"
width = {size}
height = {size}
[config]
file = "{cfg}"
[sweep]
distance_m = {scaled_distance(128)!r}
h_range_deg = [-3.0, 3.0]
v_range_deg = [0.0, 0.0]
cols = 2
rows = 1
aperture_deg = 6.0
view = "perspective"
engine = "fast"
[quilt]
width = 128
height = 64
[output]
name = "{name}"
views = false
"""
    (folder / f"{name}.toml").write_text(text, encoding="utf-8")


def test_a_single_file_preset_loads_and_a_wrong_size_one_is_refused(qtbot, mat73, presets_dir):
    from hol2lfd_qt.gui.main_window import MainWindow

    path, cfg, field = mat73
    _single_file_preset(presets_dir, "matpreset", path, cfg, 128)
    _single_file_preset(presets_dir, "matwrong", path, cfg, 256)
    win = MainWindow()  # after the presets are written: its list holds them
    qtbot.addWidget(win)
    win.show()
    page = win.pages["input"]
    page.select_preset("matpreset")
    qtbot.waitUntil(lambda: win.model.hologram is not None, timeout=WAIT_MS)
    assert win.model.hologram.shape == (128, 128) and win.model.hologram.family == "bcom32"
    np.testing.assert_array_equal(win.model.hologram.field, field)
    assert page.real_field.text() == str(path) and page.imag_field.text() == ""
    assert win.model.recipe().hologram_files() == (path,)
    assert card(page, "Variable") == "H"
    n = len(win.errors)
    page.select_preset("matwrong")
    qtbot.waitUntil(lambda: len(win.errors) > n, timeout=WAIT_MS)
    msg = str(win.errors[-1][1])
    assert "is 128 × 128, but preset matwrong is made for 256 × 256" in msg and "\n" not in msg
    assert page.preset_combo.currentText() == "matpreset"  # the refused one changed nothing
    win.close()
