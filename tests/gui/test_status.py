"""One status model (issue 14, finding 8): the status bar, the page banner and the Log show
the same state (idle, running with progress, done, error); every error, the Input page's
included, reaches the Log with its time; the status text is never cut mid-word; the card
does not pass the old hologram off as the one the fields name.

Before: Input errors never reached the Log, the card kept the old hologram while the fields
named other files, the status bar said "ready to run" during a sweep, kept stale errors and
cut text mid-word.
"""

from __future__ import annotations

import re

import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import WAIT_MS, load_ok, set_sweep, type_path, wait_valid

pytestmark = pytest.mark.gui

STAMP = re.compile(r"^\d\d:\d\d:\d\d ERROR ", re.M)


def log_text(win) -> str:
    return win.pages["log"].text.toPlainText()


def test_input_errors_reach_the_log_with_their_time(qtbot, window, pair128, tmp_path):
    page = window.pages["input"]
    type_path(qtbot, page.real_field, tmp_path / "nothing_real.exr")
    type_path(qtbot, page.imag_field, tmp_path / "nothing_imag.exr")
    assert window.model.status.state == "error"
    line = next(ln for ln in log_text(window).splitlines() if "nothing_real.exr" in ln)
    assert STAMP.match(line), line
    assert "nothing_real.exr" in page.status.text()  # the page's banner
    assert "nothing_real.exr" in window.status_text()  # and the status bar
    # Load with a missing file: the same three places
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: page._loading is None, timeout=WAIT_MS)
    assert window.status_text().startswith("error in ")
    assert len(STAMP.findall(log_text(window))) >= 2


def test_card_says_when_the_fields_name_other_files(qtbot, window, pair128, pair_factory, tmp_path):
    load_ok(qtbot, window, pair128)
    page = window.pages["input"]
    assert page.thumb.has_image
    other = pair_factory(tmp_path, 64, "other")
    type_path(qtbot, page.real_field, other[0])
    type_path(qtbot, page.imag_field, other[1])
    assert page.card_labels["Size"].text().startswith("64 × 64")
    assert "not loaded yet" in page.card_labels["Files"].text()
    assert not page.thumb.has_image  # not the old hologram's picture
    assert window.model.hologram.shape == (128, 128)  # still loaded, until Load


def test_bar_banner_and_log_agree_through_a_sweep(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=3, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    run = window.pages["run"]
    window.show_page("run")
    seen = []

    def on_view(_v):  # look at the window while the sweep runs
        bar = window._status_progress
        seen.append((window.status_text(), run.status.text(), bar.isVisibleTo(window)))
        if len(seen) == 1:
            # a quick job finishing meanwhile (a preview) does not hide the running sweep
            window.model.finish("preview", "θ = 0.0°: 64 × 64 px", page="preview")
            seen.append((window.status_text(), run.status.text(), bar.isVisibleTo(window)))

    run.view_done.connect(on_view)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    assert fin.args[0] == "result"
    bar, banner, progress_shown = seen[0]
    assert bar == banner and bar.startswith("sweep: 1 of 3 views (33 %)")
    assert progress_shown
    bar, banner, progress_shown = seen[1]
    assert bar.startswith("sweep: 1 of 3 views") and progress_shown  # not "preview: …"
    assert "1 of 3 views" in log_text(window) or "sweep: view" in log_text(window)
    # done: the same text in the bar, the banner and the Log
    assert window.model.status.state == "done"
    assert window.status_text() == run.status.text()
    assert window.status_text().startswith("sweep: done")
    assert window.status_text() in log_text(window)
    assert not window._status_progress.isVisibleTo(window)
    # the banner holds that state but does not repeat the bar's line right above it…
    assert not run.status.isVisibleTo(window)
    # …until the bar moves on: then the page still says how its own job ended
    window.model.finish("preview", "θ = 0.0°: 64 × 64 px", page="preview")
    assert window.status_text().startswith("preview: ")
    assert run.status.isVisibleTo(window) and run.status.text().startswith("sweep: done")
    assert re.match(r"\d\d:\d\d:\d\d sweep: done", run.status.toolTip())


def test_a_new_job_replaces_a_stale_error(qtbot, window, pair128, tmp_path):
    page = window.pages["input"]
    type_path(qtbot, page.real_field, tmp_path / "gone_real.exr")
    type_path(qtbot, page.imag_field, tmp_path / "gone_imag.exr")
    assert window.model.status.state == "error"
    load_ok(qtbot, window, pair128)
    assert window.model.status.state == "done"
    assert "gone_real" not in window.status_text()
    assert "gone_real" not in page.status.text()


def test_status_bar_shortens_at_a_word(qtbot, window):
    label = window._status
    window.resize(window.minimumSizeHint().width(), 500)
    words = " ".join(f"word{i:02d}" for i in range(60))
    window.model.finish("test", words)
    qtbot.waitUntil(lambda: label.text() != "", timeout=2000)
    shown = label.text()
    assert window.status_text() == f"test: {words}"  # the full text (also the tooltip)
    assert label.toolTip() == window.status_text()
    assert shown.endswith("…") and len(shown) < len(window.status_text())
    kept = shown.removesuffix("…").split()
    full = window.status_text().split()
    assert kept == full[: len(kept)]  # whole words only
