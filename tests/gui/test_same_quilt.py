"""One pipeline, seen from the window: a recipe run through the GUI session model (preset
chosen on the Input page, data folder set, Run, Save As on the Quilt page) gives the same
quilt file bytes as ``hol2lfd sweep --quilt`` for that recipe, skipped views padded black
in the same tiles (tests/app/test_pipeline.py holds the CLI/batch half)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import WAIT_MS, type_path
from tests.points_preset import QUILT, write_points_preset

from hol2lfd_qt.cli import main

pytestmark = pytest.mark.gui


@pytest.fixture
def recipe(presets_dir, tmp_path):
    """The shared points preset (tests/points_preset.py) with the reference engine, its
    files in a data folder apart from the preset."""
    data = tmp_path / "data"
    return write_points_preset(presets_dir, data, engine="reference"), data


def test_gui_quilt_file_equals_the_cli_quilt_file(qtbot, window, recipe, tmp_path, monkeypatch):
    preset, data = recipe
    cli_out = tmp_path / "cli"
    argv = ["sweep", "--preset", str(preset), "--data-dir", str(data), "--quilt", "-o"]
    assert main([*argv, str(cli_out)]) == 0

    inp = window.pages["input"]
    type_path(qtbot, inp.data_dir_field, data)
    inp.refresh_presets()
    i = inp.preset_combo.findText("pts")
    inp.preset_combo.setCurrentIndex(i)
    inp.preset_combo.activated.emit(i)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    params = window.pages["params"]
    qtbot.waitUntil(lambda: not params._timer.isActive() and params.ok, timeout=WAIT_MS)
    run = window.pages["run"]
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    assert fin.args[0] == "result"
    assert window.model.result.skipped == [0, 3]

    quilt_page = window.pages["quilt"]
    assert quilt_page.default_filename() == QUILT
    gui_out = tmp_path / "gui"
    gui_out.mkdir()
    from PySide6.QtWidgets import QFileDialog

    monkeypatch.setattr(
        QFileDialog,
        "getSaveFileName",
        staticmethod(lambda _p, _c, start, _f: (str(gui_out / start.rsplit("/", 1)[-1]), "")),
    )
    with qtbot.waitSignal(quilt_page.saved, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_S, Qt.KeyboardModifier.ControlModifier)
    gui_file, cli_file = gui_out / QUILT, cli_out / QUILT
    assert gui_file.read_bytes() == cli_file.read_bytes()

    from PIL import Image

    from hol2lfd_qt.quilt import split

    tiles = split(np.asarray(Image.open(gui_file)), window.model.layout)
    assert [int(t.max()) for t in (tiles[0], tiles[3])] == [0, 0]
    assert all(t.max() > 100 for t in (tiles[1], tiles[2]))
