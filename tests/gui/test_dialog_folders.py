"""Browse… opens where the person's files are (issue 26, 6): at the field's file, else the
last folder used there, else the session's data folder, else home — never the working
directory (a source checkout under ``make run``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog

pytestmark = pytest.mark.gui


@pytest.fixture
def dialog_starts(monkeypatch):
    """Where each file dialog opened (the dialog answers 'cancelled')."""
    starts = []

    def opened(parent, caption, start, *filters):
        starts.append(Path(start))
        return "", ""

    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(opened))
    return starts


def test_browse_opens_in_the_data_folder_then_the_last_folder(
    qtbot, window, dialog_starts, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # the working directory must never be where it opens
    data = tmp_path / "holograms"
    data.mkdir()
    page = window.pages["input"]
    window.show_page("input")
    page.real_field.edit.clear()
    qtbot.mouseClick(page.real_field.button, Qt.MouseButton.LeftButton)
    first = dialog_starts[-1]  # home (or a data folder) as an absolute path, not '' = cwd
    assert first.is_absolute() and first.is_dir() and first.resolve() != tmp_path.resolve()
    page.data_dir_field.edit.clear()  # the person types the data folder and presses Enter
    qtbot.keyClicks(page.data_dir_field.edit, str(data))
    qtbot.keyClick(page.data_dir_field.edit, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: window.model.data_dir is not None)
    for field in (page.real_field, page.imag_field, page.config_field):
        qtbot.mouseClick(field.button, Qt.MouseButton.LeftButton)
        assert dialog_starts[-1] == data
    used = tmp_path / "elsewhere"
    used.mkdir()
    page.settings.set("dirs/" + page.real_field.settings_key, str(used))
    qtbot.mouseClick(page.real_field.button, Qt.MouseButton.LeftButton)
    assert dialog_starts[-1] == used
