"""Every menu action and every shortcut of the main window, triggered as a person does.

Issue 14, finding 2: the Go menu and Alt+1…Alt+9 did nothing and printed ``KeyError:
False`` (the ``lambda k=key:`` slot received QAction's ``checked``). pytest-qt fails a test
when a slot raises, so triggering each action is a test of its slot.
"""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QKeySequence

from hol2lfd_qt.gui.main_window import PAGE_ORDER

pytestmark = pytest.mark.gui

DIGIT_KEYS = [getattr(Qt.Key, f"Key_{d}") for d in "1234567890"]


@pytest.fixture
def no_dialogs(monkeypatch):
    """Modal dialogs and the desktop launcher answer at once (as if dismissed)."""
    from PySide6.QtGui import QDesktopServices
    from PySide6.QtWidgets import QFileDialog, QMessageBox

    opened = []
    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(lambda *a, **k: ("", "")))
    monkeypatch.setattr(QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: ("", "")))
    monkeypatch.setattr(QFileDialog, "getOpenFileNames", staticmethod(lambda *a, **k: ([], "")))
    monkeypatch.setattr(QFileDialog, "getExistingDirectory", staticmethod(lambda *a, **k: ""))
    monkeypatch.setattr(QMessageBox, "about", staticmethod(lambda *a, **k: opened.append("about")))
    monkeypatch.setattr(
        QDesktopServices, "openUrl", staticmethod(lambda url: opened.append(url) or False)
    )
    return opened


def test_go_menu_shows_each_page(qtbot, window):
    assert len(window.go_actions) == len(PAGE_ORDER)
    for key, act in zip(reversed(PAGE_ORDER), reversed(window.go_actions), strict=True):
        act.trigger()  # QAction.triggered passes checked=False: must not reach the slot
        assert window.current_page() == key
    # through the menu bar, as a click on the menu entry does
    go = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Go")
    for key, act in zip(PAGE_ORDER, go.actions(), strict=True):
        act.setCheckable(True)  # a checkable action sends checked=True
        act.trigger()
        act.setCheckable(False)
        assert window.current_page() == key


def test_alt_digit_shortcuts_switch_pages(qtbot, window):
    for i, key in enumerate(PAGE_ORDER):
        if i >= len(DIGIT_KEYS):
            break
        # start from another page so that each shortcut visibly moves
        window.show_page(PAGE_ORDER[(i + 1) % len(PAGE_ORDER)])
        qtbot.keyClick(window, DIGIT_KEYS[i], Qt.KeyboardModifier.AltModifier)
        assert window.current_page() == key, f"Alt+{(i + 1) % 10} should show {key}"


def test_every_menu_action_has_a_working_slot(qtbot, window, no_dialogs):
    """Each action of each menu, triggered with nothing loaded: no exception, and the
    actions that need a hologram say so in the status bar instead of failing silently."""
    seen = []
    for top in window.menuBar().actions():
        for act in top.menu().actions():
            if act.isSeparator() or act is window.quit_action:
                continue
            seen.append(act.text())
            act.trigger()
            qtbot.wait(1)
    assert {"&Open EXR pair…", "&Save quilt as…", "&Run sweep", "&Cancel"} <= set(seen)
    assert {"Send to &display", "&Preview", "&Autofocus", "&User guide", "&About hol2lfd"} <= set(
        seen
    )
    assert "about" in no_dialogs  # About opened its box
    # F1 without a desktop launcher: the error names the guide and is in the Log
    assert any("user guide" in where for where, _ in window.errors)
    log = window.pages["log"].text.toPlainText()
    assert "no desktop launcher could open" in log


def test_shortcuts_reach_their_actions(qtbot, window, no_dialogs):
    keys = {
        window.open_action: QKeySequence.StandardKey.Open,
        window.run_action: QKeySequence("Ctrl+R"),
        window.preview_action: QKeySequence("Ctrl+P"),
        window.autofocus_action: QKeySequence("Ctrl+F"),
        window.help_action: QKeySequence.StandardKey.HelpContents,
    }
    for act, seq in keys.items():
        assert act.shortcut().matches(QKeySequence(seq)) == QKeySequence.SequenceMatch.ExactMatch
    qtbot.keyClick(window, Qt.Key.Key_P, Qt.KeyboardModifier.ControlModifier)
    assert window.current_page() == "preview"
    qtbot.keyClick(window, Qt.Key.Key_O, Qt.KeyboardModifier.ControlModifier)
    assert window.current_page() == "input"
    qtbot.keyClick(window, Qt.Key.Key_F, Qt.KeyboardModifier.ControlModifier)
    assert window.current_page() == "preview"
    qtbot.keyClick(window, Qt.Key.Key_Escape)  # nothing runs: harmless
    qtbot.keyClick(window, Qt.Key.Key_F1)
    assert no_dialogs and not isinstance(no_dialogs[-1], str)  # the guide's URL was asked for


def test_ctrl_q_closes_the_window(qtbot, window):
    assert window.isVisible()
    qtbot.keyClick(window, Qt.Key.Key_Q, Qt.KeyboardModifier.ControlModifier)
    qtbot.waitUntil(lambda: not window.isVisible(), timeout=5000)


@pytest.mark.parametrize("key", PAGE_ORDER)
def test_every_button_of_every_page(qtbot, window, no_dialogs, key):
    """Each enabled button of each page clicked once with nothing loaded: no slot raises
    (pytest-qt fails the test when one does), the window stays usable, and a button that
    cannot act says why in the status (an error reaches the Log)."""
    from PySide6.QtWidgets import QAbstractButton, QTabBar

    window.show_page(key)
    page = window.pages[key]
    buttons = [
        b
        for b in page.findChildren(QAbstractButton)
        if b.isVisibleTo(page) and not isinstance(b.parent(), QTabBar)
    ]
    assert buttons or key == "log", key
    for b in buttons:
        if not b.isEnabled():
            continue
        qtbot.mouseClick(b, Qt.MouseButton.LeftButton)
        qtbot.waitUntil(lambda: not window.pool.running, timeout=60_000)
    assert window.isVisible() and window.current_page() == key
    n_errors = len(window.errors)
    log = window.pages["log"].text.toPlainText()
    assert log.count(" ERROR ") >= n_errors  # every error reached the Log


def test_every_button_with_a_hologram_and_a_quilt(qtbot, window, no_dialogs, pair128):
    """The same after loading a hologram and making a quilt, when most buttons are enabled."""
    from PySide6.QtWidgets import QAbstractButton, QTabBar
    from tests.gui.helpers import load_ok, set_sweep, wait_valid

    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    window.run_action.trigger()
    qtbot.waitUntil(lambda: window.model.quilt is not None, timeout=60_000)
    clicked = 0
    for key in PAGE_ORDER:
        window.show_page(key)
        page = window.pages[key]
        for b in page.findChildren(QAbstractButton):
            if isinstance(b.parent(), QTabBar) or not b.isVisibleTo(page) or not b.isEnabled():
                continue
            qtbot.mouseClick(b, Qt.MouseButton.LeftButton)
            qtbot.waitUntil(lambda: not window.pool.running, timeout=60_000)
            clicked += 1
    assert clicked > 30
    assert window.model.quilts  # nothing clicked lost the quilt
    assert window.isVisible()
