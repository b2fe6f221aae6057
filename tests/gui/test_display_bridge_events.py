"""The Display page hears Bridge's event stream (issue 24, item 1), driven as a person
does: start the mock device, connect over its Bridge (the mock's own event-stream port),
send a quilt — it is reported shown when "New Item Playing" names it, the bar follows
Bridge's Progress events — and a display unplugged / plugged in on the mock updates the
device list."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

pytestmark = pytest.mark.gui

WAIT_MS = 120_000


def file_names(obj):
    """Every string in the mock Bridge's recorded calls that names a .png file."""
    if isinstance(obj, str):
        return [obj.removeprefix("file://")] if obj.endswith(".png") else []
    if isinstance(obj, dict):
        obj = list(obj.values())
    if isinstance(obj, list | tuple):
        return [p for x in obj for p in file_names(x)]
    return []


def devices_text(disp) -> str:
    tree = disp.devices
    return " | ".join(
        " ".join(tree.topLevelItem(i).text(c) for c in range(tree.columnCount()))
        for i in range(tree.topLevelItemCount())
    )


def test_bridge_events_on_the_display_page(qtbot, window, pair128):
    from hol2lfd_qt.gui.pages.display import MOCK_BRIDGE_LABEL

    real, imag, cfg = pair128
    inp, params, run, disp = (window.pages[k] for k in ("input", "params", "run", "display"))
    window.show_page("display")
    with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
        qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)
    assert disp.info.transport == "service"
    disp.transport.setCurrentIndex(disp.transport.findText(MOCK_BRIDGE_LABEL))
    assert disp.address.text() == disp.mock_bridge.address
    with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
        qtbot.mouseClick(disp.connect_button, Qt.MouseButton.LeftButton)
    assert disp.info.transport == "bridge" and disp.display.events is not None
    assert "(connected)" in devices_text(disp) and " ok " in f" {devices_text(disp)} "
    # unplugged on the mock: the list follows; plugged in again: back
    disp.mock_bridge.unplug()
    qtbot.waitUntil(lambda: disp.info.state == "unplugged", timeout=WAIT_MS)
    assert "unplugged" in devices_text(disp) and "unplugged" in window.status_text()
    disp.mock_bridge.plug()
    qtbot.waitUntil(lambda: disp.info.state == "ok", timeout=WAIT_MS)
    assert " ok " in f" {devices_text(disp)} "
    # a quilt sent: shown when Bridge names it playing; progress while it loads
    inp.set_files(str(real), str(imag), str(cfg))
    qtbot.mouseClick(inp.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    params.cols.setValue(2)
    params.rows.setValue(1)
    params.theta_min.setValue(-3)
    params.theta_max.setValue(3)
    qtbot.waitUntil(lambda: not params._timer.isActive() and params.ok, timeout=WAIT_MS)
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS):
        qtbot.keyClick(window, Qt.Key.Key_R, Qt.KeyboardModifier.ControlModifier)
    fractions = []
    disp.bridge.loading.connect(fractions.append)
    window.show_page("display")
    with qtbot.waitSignal(disp.sent, timeout=WAIT_MS):
        qtbot.mouseClick(disp.send_button, Qt.MouseButton.LeftButton)
    assert "New Item Playing" in window.status_text()
    assert disp.display.shown.fields["playlist_name"] in window.status_text()
    qtbot.waitUntil(lambda: bool(fractions), timeout=WAIT_MS)
    assert all(0.0 <= f <= 1.0 for f in fractions)
    # Live over the Bridge: its quilts are temporary files, removed once the next is shown
    # and on close; none lands beside the hologram
    import os

    before = sorted(os.listdir(real.parent))
    disp.live.check.click()
    qtbot.waitUntil(lambda: any(e.kind == "full" for e in disp.live.events), timeout=WAIT_MS)
    assert [e.kind for e in disp.live.events][0] in ("coarse", "full")
    disp.live.check.click()
    assert not disp.live.on
    qtbot.waitUntil(lambda: disp.live.label.text() == "off", timeout=WAIT_MS)  # closed
    assert sorted(os.listdir(real.parent)) == before
    casts = [p for p in file_names(disp.mock_bridge.calls) if "hol2lfd-live" in p]
    assert casts and not any(os.path.exists(p) for p in casts)  # temporary, removed
    # a Bridge that never says "New Item Playing": one line, after its timeout
    disp.mock_bridge.silence.add("New Item Playing")
    n = len(window.errors)
    qtbot.mouseClick(disp.send_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(window.errors) > n, timeout=WAIT_MS)
    msg = str(window.errors[-1][1])
    assert "reported no 'New Item Playing'" in msg and "\n" not in msg
    assert "New Item Playing" in window.status_text()


def test_one_portrait_entry_in_the_model_list(qtbot, window):
    """Issue 26, 7: the Model list names the Portrait once (the real unit's calibration);
    the keyboard walks the list without meeting a second one."""
    disp = window.pages["display"]
    combo = disp.model_combo
    shown = [combo.itemText(i) for i in range(combo.count()) if not combo.view().isRowHidden(i)]
    assert sum("Portrait" in t for t in shown) == 1
    combo.setFocus()
    combo.setCurrentIndex(0)
    seen = []
    for _ in range(combo.count()):
        qtbot.keyClick(combo, Qt.Key.Key_Down)
        seen.append(combo.currentText())
    assert sum("Portrait" in t for t in set(seen)) == 0  # the first entry is the only one
