"""Autofocus as a person uses it (issue 14, finding 7): a cancellable worker with progress,
coarse to fine, its result on the Preview page (the distance, sharpness against distance,
Apply). Before, it ran with no progress, Esc was ignored and the result reached only the
Log, as raw floats."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import WAIT_MS, load_ok, set_sweep, wait_valid

pytestmark = pytest.mark.gui


@pytest.fixture
def preview(qtbot, window, pair128):
    load_ok(qtbot, window, pair128)
    set_sweep(qtbot, window, cols=2, rows=1, theta=5)
    wait_valid(qtbot, window, True)
    window.show_page("preview")
    return window.pages["preview"]


def test_escape_cancels_autofocus_and_keeps_the_distance(qtbot, window, preview, monkeypatch):
    import threading

    import hol2lfd_qt.optics.focus as focus

    params = window.pages["params"]
    before = params.distance.value()
    pressed = threading.Event()
    real_sharpness = focus.sharpness
    calls = []

    def held(img, metric="tenengrad", **kw):  # after the first distance, wait for the Esc
        calls.append(1)
        if len(calls) > 1:
            pressed.wait(30)
        return real_sharpness(img, metric, **kw)

    monkeypatch.setattr(focus, "sharpness", held)

    autofocus_states = []

    def on_status(st):
        if st.job == "autofocus":
            autofocus_states.append(st)
        if st.job == "autofocus" and st.state == "running" and st.fraction and not pressed.is_set():
            assert preview.focus_cancel.isEnabled()  # the person sees progress, presses Esc
            qtbot.keyClick(window, Qt.Key.Key_Escape)
            pressed.set()

    window.model.on("status", on_status)
    with qtbot.waitSignal(preview.focus_finished, timeout=WAIT_MS) as fin:
        qtbot.keyClick(window, Qt.Key.Key_F, Qt.KeyboardModifier.ControlModifier)
    assert fin.args[0] == "cancelled"
    assert params.distance.value() == before
    assert preview.last_focus is None and not preview.apply_button.isEnabled()
    assert preview.focus_button.isEnabled()  # ready again
    # the autofocus job ended idle, "cancelled" (a preview render may finish after it)
    last = autofocus_states[-1]
    assert last.state == "idle" and "cancelled" in last.text()
    assert "autofocus" not in window.model.running
    assert "autofocus: cancelled" in window.pages["log"].text.toPlainText()


def test_result_shows_distance_plot_and_apply(qtbot, window, preview):
    fractions = []
    window.model.on(
        "status", lambda st: fractions.append(st.fraction) if st.job == "autofocus" else None
    )
    with qtbot.waitSignal(preview.focus_finished, timeout=WAIT_MS) as fin:
        qtbot.mouseClick(preview.focus_button, Qt.MouseButton.LeftButton)
    assert fin.args[0] == "result"
    res = preview.last_focus
    # progress went up step by step (status bar and the page's bar)
    running = [f for f in fractions if f is not None]
    assert len(running) > 10 and running == sorted(running)
    assert preview.focus_progress.value() == 1000
    # the distance in words, the curve with the chosen distance marked
    text = preview.focus_label.text()
    assert f"z = {res.best_m * 1e3:.4f} mm" in text
    plot = preview.focus_plot
    assert len(plot.distances_m) >= 25 and plot.chosen_m == res.best_m
    assert plot.distances_m[0] < res.best_m < plot.distances_m[-1]
    assert res.best_m in res.distances_m  # on the plotted curve
    # coarse to fine: finer samples near the best than the first, uniform scan's step
    first_step = plot.distances_m[1] - plot.distances_m[0]
    assert min(abs(z - res.best_m) for z in res.distances_m if z != res.best_m) <= first_step
    # Apply puts it into the sweep (Parameters page)
    qtbot.mouseClick(preview.apply_button, Qt.MouseButton.LeftButton)
    assert window.pages["params"].distance.value() == pytest.approx(res.best_m * 1e3, abs=1e-5)
    assert window.model.params.distance_m == pytest.approx(res.best_m, abs=1e-8)
