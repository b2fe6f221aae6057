"""GUI "Save views…" writes as the CLI does: staged, never mixing two saves, never
removing a file the program did not make, and asking before writing beside one."""

from __future__ import annotations

import json

import pytest
from PySide6.QtWidgets import QMessageBox
from tests.gui.helpers import WAIT_MS, load_ok, run_sweep, set_sweep, wait_valid

pytestmark = pytest.mark.gui


def save(qtbot, window, folder, monkeypatch, answer=None):
    """Press Save views… and pick ``folder``; ``answer`` the reply to a question."""
    from PySide6.QtWidgets import QFileDialog

    asked = []

    def question(*args, **kw):
        asked.append(args[2])
        return answer

    monkeypatch.setattr(QFileDialog, "getExistingDirectory", lambda *a, **k: str(folder))
    monkeypatch.setattr(QMessageBox, "question", staticmethod(question))
    run = window.pages["run"]
    qtbot.waitUntil(run.save_views_button.isEnabled, timeout=WAIT_MS)  # the last save done
    if answer == QMessageBox.StandardButton.No:
        run.save_views_button.click()
        return asked
    with qtbot.waitSignal(run.views_written, timeout=WAIT_MS):
        run.save_views_button.click()
    return asked


def names(folder):
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


def test_second_save_replaces_the_first_and_keeps_the_users_files(
    qtbot, window, pair128, tmp_path, monkeypatch
):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=3, rows=1, theta=6)
    wait_valid(qtbot, window, True)
    assert run_sweep(qtbot, window) == "result"
    out = tmp_path / "views"
    assert save(qtbot, window, out, monkeypatch) == []  # a new folder: no question
    first = names(out)
    assert len(first) == 4 and "views.json" in first

    # a second, different sweep saved into the same folder: the old views go, no mixing
    set_sweep(qtbot, window, cols=2, rows=1, theta=4)
    wait_valid(qtbot, window, True)
    assert run_sweep(qtbot, window) == "result"
    assert save(qtbot, window, out, monkeypatch) == []  # only our own files there
    second = names(out)
    doc = json.loads((out / "views.json").read_text())
    assert sorted(v["file"] for v in doc["views"]) == sorted(n for n in second if n != "views.json")
    assert len(second) == 3 and set(first) & set(second) == {"views.json"}

    # the person's file in the folder: asked first; No leaves everything as it was
    (out / "notes.txt").write_text("mine")
    before = {n: (out / n).read_bytes() for n in names(out)}
    asked = save(qtbot, window, out, monkeypatch, QMessageBox.StandardButton.No)
    assert len(asked) == 1 and "notes.txt" in asked[0]
    assert {n: (out / n).read_bytes() for n in names(out)} == before
    assert "left as it was" in window.status_text()
    # Yes: the views are written, the person's file is kept
    asked = save(qtbot, window, out, monkeypatch, QMessageBox.StandardButton.Yes)
    assert len(asked) == 1
    assert (out / "notes.txt").read_text() == "mine" and names(out) == sorted(before)
