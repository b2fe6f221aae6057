"""Every page and every tab inside it, there and back, clicked as a person clicks the tab
bars (issue 26, finding 1).

Before: Compare → "RD plot" → "Views" froze the window, then Qt died of a stack overflow
(QScrollArea::eventFilter → QWidget::resize → QLabel::heightForWidth, ~92,000 frames): a
word-wrapped label in a resizable scroll area. The walk watches every scroll area's
content: a resize nested inside another resize of the same widget more than a few levels
deep is that recursion; the watcher swallows it there (so the test fails instead of the
process dying) and the test names where it happened.
"""

from __future__ import annotations

import pytest
from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtWidgets import QApplication, QScrollArea, QTabWidget

from hol2lfd_qt.gui.main_window import PAGE_ORDER

pytestmark = pytest.mark.gui

MAX_DEPTH = 8  # nested resizes of one widget that still count as layout settling


class ResizeRecursionWatch(QObject):
    """Stands between each scroll area and its content: it hands the content's Resize
    events to the area's own filter, counting how deeply they nest; past ``MAX_DEPTH``
    it records the content's name and swallows the event, ending the recursion."""

    def __init__(self):
        super().__init__()
        self.areas: dict[int, QScrollArea] = {}
        self.depth: dict[int, int] = {}
        self.runaway: list[str] = []

    def watch(self, area: QScrollArea) -> None:
        content = area.widget()
        content.removeEventFilter(area)
        content.installEventFilter(self)
        self.areas[id(content)] = area

    def eventFilter(self, obj, event):  # noqa: N802 (Qt's name)
        area = self.areas.get(id(obj))
        if area is None:
            return False
        key = id(obj)
        if event.type() == QEvent.Type.Resize and self.depth.get(key, 0) >= MAX_DEPTH:
            name = obj.objectName() or type(obj).__name__
            if name not in self.runaway:
                self.runaway.append(name)
            return True
        self.depth[key] = self.depth.get(key, 0) + 1
        try:
            return area.eventFilter(obj, event)
        finally:
            self.depth[key] -= 1


def click_tab(qtbot, tabs: QTabWidget, index: int) -> None:
    bar = tabs.tabBar()
    qtbot.mouseClick(bar, Qt.MouseButton.LeftButton, pos=bar.tabRect(index).center())
    QApplication.processEvents()
    assert tabs.currentIndex() == index, (tabs.objectName(), index)


def walk(qtbot, win) -> list[str]:
    """Click to each page, walk its tab widgets to every tab and back; return the path of
    every click, for the failure message."""
    path = []
    for key in PAGE_ORDER:
        click_tab(qtbot, win.tabs, PAGE_ORDER.index(key))
        path.append(key)
        for tabs in win.pages[key].findChildren(QTabWidget):
            n = tabs.count()
            for i in [*range(n), *range(n - 2, -1, -1)]:  # there and back: 0 1 2 1 0
                click_tab(qtbot, tabs, i)
                path.append(f"{key}:{tabs.tabText(i)}")
    for key in reversed(PAGE_ORDER):  # and back through the pages
        click_tab(qtbot, win.tabs, PAGE_ORDER.index(key))
    return path


def watched(win) -> ResizeRecursionWatch:
    watch = ResizeRecursionWatch()
    for area in win.findChildren(QScrollArea):
        if area.widget() is not None:
            watch.watch(area)
    return watch


@pytest.mark.parametrize("size", [(1280, 1024), (800, 600)])
def test_every_page_and_every_tab_there_and_back(qtbot, window, size):
    watch = watched(window)
    window.resize(*size)
    QApplication.processEvents()
    path = walk(qtbot, window)
    assert "compare:RD plot" in path and "compare:Views" in path  # the walk saw the tabs
    assert watch.runaway == [], f"resize recursion in {watch.runaway} walking {path}"
    assert window.current_page() == PAGE_ORDER[0]


def test_the_walk_finds_the_recursion_when_the_fix_is_undone(qtbot, monkeypatch):
    """The probe: with the pages' scroll content reporting height-for-width again (as a
    plain QVBoxLayout does), the walk finds the runaway resize on the Compare page."""
    from PySide6.QtWidgets import QVBoxLayout

    from hol2lfd_qt.gui.main_window import MainWindow
    from hol2lfd_qt.gui.widgets import ScrollContentLayout

    monkeypatch.setattr(
        ScrollContentLayout, "hasHeightForWidth", lambda self: QVBoxLayout.hasHeightForWidth(self)
    )
    win = MainWindow()
    qtbot.addWidget(win)
    win.resize(1280, 1024)
    watch = watched(win)
    win.show()
    qtbot.waitExposed(win)
    walk(qtbot, win)
    win.close()
    assert "compare_content" in watch.runaway
