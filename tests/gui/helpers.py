"""What the window tests share: waiting for the window, typing into its fields, loading
a pair, setting the sweep, running a sweep or an SHT job (pytest-qt, offscreen).

One module imported by the tests (no test module imports another's).
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt

WAIT_MS = 60_000  # generous: the machine is shared

#: behind (+y, z < 0), at the centre, in front (−y, z > 0); a = 1.60 µm, k·a = 20.1
POINTS_UM = np.array([[0.6, 1.1, -1.0], [0.0, 0.0, 0.0], [-0.6, -1.1, 1.0]])


def type_path(qtbot, field, path) -> None:
    field.edit.clear()
    qtbot.keyClicks(field.edit, str(path))
    qtbot.keyClick(field.edit, Qt.Key.Key_Return)


def load_pair(qtbot, win, real, imag, cfg=None) -> None:
    page = win.pages["input"]
    type_path(qtbot, page.real_field, real)
    type_path(qtbot, page.imag_field, imag)
    if cfg is not None:
        type_path(qtbot, page.config_field, cfg)
    qtbot.mouseClick(page.load_button, Qt.MouseButton.LeftButton)


def load_ok(qtbot, win, pair) -> None:
    load_pair(qtbot, win, *pair)
    page = win.pages["input"]  # Enter loads too: wait until the last of the loads is done
    qtbot.waitUntil(
        lambda: win.model.hologram is not None and page._loading is None and not page._load_again,
        timeout=WAIT_MS,
    )


def wait_valid(qtbot, win, expected: bool) -> None:
    params = win.pages["params"]
    qtbot.waitUntil(lambda: not params._timer.isActive(), timeout=WAIT_MS)
    qtbot.waitUntil(lambda: params.ok is expected, timeout=WAIT_MS)


def set_sweep(qtbot, win, *, cols, rows, theta=None, engine="reference") -> None:
    p = win.pages["params"]
    p.cols.setValue(cols)
    p.rows.setValue(rows)
    if theta is not None:
        p.theta_min.setValue(-theta)
        p.theta_max.setValue(theta)
    p.engine.setCurrentIndex(p.engine.findData(engine))


def wait_plan(qtbot, page) -> None:
    qtbot.waitUntil(
        lambda: not page._timer.isActive() and page._obj_worker is None, timeout=WAIT_MS
    )
    qtbot.waitUntil(lambda: page.current_plan is not None or bool(page.plan_error), timeout=WAIT_MS)


def click(qtbot, button) -> None:
    assert button.isEnabled(), button.objectName()
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)


def run_job(qtbot, page, button, job: str) -> str:
    with qtbot.waitSignal(
        page.finished, timeout=WAIT_MS, check_params_cb=lambda j, _o: j == job
    ) as blocker:
        click(qtbot, button)
    return blocker.args[1]


def use_points_csv(qtbot, page, tmp_path, points_um=POINTS_UM):
    path = tmp_path / "points.csv"
    rows = ["x,y,z,amplitude"] + [
        f"{float(x) * 1e-6!r},{float(y) * 1e-6!r},{float(z) * 1e-6!r},1.0" for x, y, z in points_um
    ]
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    page.source.setCurrentIndex(page.source.findData("csv"))
    page.csv_field.set_text(str(path))
    wait_plan(qtbot, page)
    return path


def run_sweep(qtbot, win) -> str:
    run = win.pages["run"]
    win.show_page("run")
    with qtbot.waitSignal(run.finished, timeout=WAIT_MS) as fin:
        qtbot.mouseClick(run.run_button, Qt.MouseButton.LeftButton)
    return fin.args[0]


def batch_page(qtbot, preset: str, out_dir):
    """A new window (made after the preset was written, so its list holds it) on the
    Batch page with ``preset`` queued by its button and the output folder set; returns
    (window, page)."""
    from hol2lfd_qt.gui.main_window import MainWindow

    window = MainWindow()
    qtbot.addWidget(window)
    window.show()
    page = window.pages["batch"]
    window.tabs.setCurrentWidget(page)
    page.out_dir.setText(str(out_dir))
    page.preset_combo.setCurrentIndex(page.preset_combo.findText(preset))
    qtbot.mouseClick(page.add_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(page.run_button.isEnabled, timeout=WAIT_MS)
    return window, page
