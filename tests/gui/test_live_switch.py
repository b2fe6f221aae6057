"""The Display page's Live switch (issue 24, item 2), driven as a person does: start the
mock device, load a hologram, tick "Live", change the sweep several times quickly; the
quilts arrive on the mock in order (coarse, then full), superseded changes are
cancelled, the page says which quilt is coarse, and nothing is written to the folders."""

from __future__ import annotations

import os

import pytest
from PySide6.QtCore import Qt

pytestmark = pytest.mark.gui

WAIT_MS = 120_000


def test_live_follows_the_sweep_and_cancels_stale_quilts(
    qtbot, window, pair128, tmp_path, monkeypatch
):
    real, imag, cfg = pair128
    before = sorted(os.listdir(real.parent))
    monkeypatch.chdir(tmp_path)  # nothing may appear in the working folder either
    inp, params, disp = (window.pages[k] for k in ("input", "params", "display"))
    inp.set_files(str(real), str(imag), str(cfg))
    qtbot.mouseClick(inp.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    window.show_page("display")
    live = disp.live
    live.check.click()  # not connected yet: refused, says why
    assert not live.check.isChecked() and "connect to a display first" in live.label.text()
    with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
        qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)
    params.cols.setValue(8)  # more views than the coarse quilt's 6
    params.rows.setValue(1)
    params.theta_min.setValue(-4)
    params.theta_max.setValue(4)
    params.validate()  # what its change timer does
    lines = []  # the status line as each progress step reaches the window
    live.progressed.connect(lambda *_: lines.append(live.label.text()))
    live.check.click()
    assert live.on
    qtbot.waitUntil(lambda: any(e.kind == "full" for e in live.events), timeout=WAIT_MS)
    # while the full quilt computed, the line said how far it was (after the note of the
    # coarse quilt, or "rendering…" while that one is still on its way to the display)
    assert any(t.startswith("on: ") and "; full quilt: 7 of 8 views…" in t for t in lines)
    assert live.label.text().startswith("on: full: 8 views")  # then the full quilt's
    first = [e.kind for e in live.events]
    assert first[0] == "coarse" and first[-1] == "full"
    # the page shows what the panel makes of the full quilt, as after a Send
    assert disp.last_sent is None  # nothing was sent by hand: the live quilt made it
    qtbot.waitUntil(lambda: disp.native is not None, timeout=WAIT_MS)
    assert disp.native.shape[:2] == (2048, 1536)  # the Portrait's panel
    assert "coarse" in live.events[0].quilt.note
    # three changes in a row, as fast as a person dragging a slider
    for t in (5, 6, 7):
        params.theta_max.setValue(t)
        params.validate()
    qtbot.waitUntil(
        lambda: live.events[-1].kind == "full" and live.events[-1].change == 4, timeout=WAIT_MS
    )
    evs = live.events[len(first) :]
    changes = [e.change for e in evs]
    assert changes == sorted(changes)  # in order
    ends = {c: [e.kind for e in evs if e.change == c][-1] for c in set(changes)}
    assert ends[4] == "full" and "cancelled" in (ends.get(2), ends.get(3))
    for c, kinds in ((c, [e.kind for e in evs if e.change == c]) for c in set(changes)):
        assert kinds in (["coarse", "full"], ["cancelled"], ["coarse", "cancelled"]), (c, kinds)
    last = live.events[-1]
    assert last.recipe.sweep.h_range_deg == (-4.0, 7.0)
    assert last.quilt.note.startswith("full") and "full" in live.label.text()
    # the mock received every quilt shown: coarse and full ones, the last the full one
    shown = [e for e in live.events if e.kind in ("coarse", "full")]
    assert len(disp.mock.shown) >= len(shown)
    # the fit beside the switch: one more change, its full quilt cropped
    n = len(live.events)
    live.fit.setCurrentIndex(live.fit.findData("crop"))
    qtbot.waitUntil(
        lambda: live.events[-1].kind == "full" and live.events[-1].change == 5, timeout=WAIT_MS
    )
    assert all(e.change == 5 for e in live.events[n:])
    assert live.events[-1].recipe.quilt.fit == "crop"
    letterboxed, cropped = live.events[n - 1].quilt.quilt, live.events[-1].quilt.quilt
    assert letterboxed.shape == cropped.shape and (letterboxed != cropped).any()
    # off, and nothing was written to the hologram's folder or the working folder
    live.check.click()
    assert not live.on
    qtbot.waitUntil(lambda: live.label.text() == "off", timeout=WAIT_MS)
    assert sorted(os.listdir(real.parent)) == before
    assert set(os.listdir(tmp_path)) <= {"settings", "presets"}  # the fixtures' own


def test_the_preview_slider_names_the_tile_the_display_shows(qtbot, window, pair128):
    """Issue 24, 2: the Preview slider's view and the display agree on which view is which:
    at each sweep angle θ_i the Preview page names quilt tile i (the tile the quilt, live
    or run, puts the view of θ_i in)."""
    real, imag, cfg = pair128
    inp, params, prev = (window.pages[k] for k in ("input", "params", "preview"))
    inp.set_files(str(real), str(imag), str(cfg))
    qtbot.mouseClick(inp.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    params.cols.setValue(8)
    params.rows.setValue(1)
    params.theta_min.setValue(-4)
    params.theta_max.setValue(4)
    params.validate()
    window.show_page("preview")
    angles = window.model.recipe().sweep.angles_deg()
    assert len(angles) == 8
    for i, (theta, _phi) in enumerate(angles):
        prev.slider.setFocus()
        prev.slider.setValue(round(theta * 10))  # what the arrow keys reach (0.1° steps)
        assert prev.tile() == i
        assert prev.angle_label.text().endswith(f"quilt tile {i}")


def test_turning_live_off_does_not_wait_for_a_slow_display(qtbot, window, pair128, monkeypatch):
    """A quilt on its way to a display that takes its time (a Bridge answering within its
    timeout): unticking "Live" returns while that show is still blocked, the page says it
    is finishing, and "off" follows once the show is done; a disconnect waits for it."""
    import threading

    real, imag, cfg = pair128
    inp, params, disp = (window.pages[k] for k in ("input", "params", "display"))
    inp.set_files(str(real), str(imag), str(cfg))
    qtbot.mouseClick(inp.load_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: window.model.hologram is not None, timeout=WAIT_MS)
    window.show_page("display")
    with qtbot.waitSignal(disp.connected, timeout=WAIT_MS):
        qtbot.mouseClick(disp.mock_button, Qt.MouseButton.LeftButton)
    params.cols.setValue(4)
    params.rows.setValue(1)
    params.validate()
    entered, release, done = threading.Event(), threading.Event(), threading.Event()
    real_show = disp.display.show

    def slow_show(*args, **kw):
        entered.set()
        release.wait(60)  # the test lets it go
        try:
            return real_show(*args, **kw)
        finally:
            done.set()

    monkeypatch.setattr(disp.display, "show", slow_show)
    live = disp.live
    live.check.click()
    qtbot.waitUntil(entered.is_set, timeout=WAIT_MS)
    live.check.click()  # off while the show is blocked
    returned_before_the_show_ended = not done.is_set()
    release.set()
    assert returned_before_the_show_ended and not live.on
    assert live.label.text().startswith("off (finishing")
    qtbot.waitUntil(lambda: live.label.text() == "off", timeout=WAIT_MS)
    assert done.is_set()
    # on again and a disconnect: the disconnect closes the session before the display
    entered.clear()
    live.check.click()
    qtbot.waitUntil(entered.is_set, timeout=WAIT_MS)
    disp.disconnect_display()
    assert not live.on and live.label.text() == "off" and disp.display is None
