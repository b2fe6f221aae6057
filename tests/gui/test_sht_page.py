"""The SHT page driven through its widgets (pytest-qt, offscreen).

Small objects (k·a ≈ 20, λ = 0.5 µm): the plan follows the radius and refuses a sphere
inside the object; the amplitude/phase maps equal direct summation of spherical waves; the
views of three points, handed to the Quilt page as a quilt, put each point where
x' = x cos θ − z sin θ predicts; runs cancel.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from PySide6.QtCore import Qt
from tests.gui.helpers import POINTS_UM, WAIT_MS, click, run_job, use_points_csv, wait_plan

pytestmark = pytest.mark.gui

LAMBDA = 0.5e-6


@pytest.fixture
def sht(qtbot, window):
    page = window.pages["sht"]
    window.show_page("sht")
    wait_plan(qtbot, page)
    return page


def rule(ka: float) -> int:
    """The band-limit rule of SHT.md, written out here."""
    return math.ceil(ka + 4 * ka ** (1 / 3) + 10)


def test_plan_follows_radius_and_refuses_sphere_inside_object(qtbot, window, sht, tmp_path):
    page = sht
    use_points_csv(qtbot, page, tmp_path)
    a = float(np.linalg.norm(POINTS_UM, axis=1).max())  # µm
    ka = 2 * np.pi / LAMBDA * a * 1e-6
    page.wavelength.setValue(LAMBDA * 1e9)
    page.radius.setValue(3 * a)
    wait_plan(qtbot, page)
    text = page.plan_label.text()
    assert f"k·a = {ka:.1f}" in text and "R/a = 3 " in text.replace(",", " ")
    assert page.current_plan.lmax == rule(ka)  # far from the object: the rule
    assert not page.warning.isVisible()
    assert page.run_button.isEnabled()

    # close to the object: lmax raised above the rule and an accuracy banner
    page.radius.setValue(1.1 * a)
    wait_plan(qtbot, page)
    assert "R/a = 1.1" in page.plan_label.text()
    assert page.current_plan.lmax > rule(ka)
    assert page.warning.isVisible() and "too close" in page.warning.text()
    assert page.run_button.isEnabled()  # a warning, not a refusal

    # inside the object: refused, visibly, and logged
    page.radius.setValue(0.5 * a)
    wait_plan(qtbot, page)
    assert page.current_plan is None
    assert page.plan_status.property("kind") == "error"
    assert "must lie outside the object" in page.plan_status.text()
    assert not page.run_button.isEnabled()
    assert "must lie outside the object" in window.log_page.text.toPlainText()

    # the window stays usable: other pages, then a valid radius runs again
    window.show_page("quilt")
    window.show_page("sht")
    page.radius.setValue(4 * a)
    wait_plan(qtbot, page)
    assert page.current_plan is not None and page.run_button.isEnabled()
    assert page.plan_status.property("kind") == "info"

    # a malformed CSV names the file and line; the page stays usable
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z,amplitude\n0,0,0,1\n1e-6,oops,0,1\n", encoding="utf-8")
    page.csv_field.set_text(str(bad))
    wait_plan(qtbot, page)
    qtbot.waitUntil(lambda: any(w == "SHT object" for w, _ in window.errors), timeout=WAIT_MS)
    assert f"{bad}:3" in page.plan_status.text()
    assert not page.run_button.isEnabled()
    page.source.setCurrentIndex(page.source.findData("three"))
    wait_plan(qtbot, page)
    assert page.current_plan is not None


def test_small_run_shows_maps_equal_to_direct_summation(qtbot, window, sht, tmp_path, monkeypatch):
    from hol2lfd_qt.sht import direct_field, load_field_npz, radius

    page = sht
    page.source.setCurrentIndex(page.source.findData("three"))
    page.size.setValue(1.6)
    page.wavelength.setValue(LAMBDA * 1e9)
    page.radius.setValue(5.0)
    wait_plan(qtbot, page)
    a = radius(page.obj)
    assert 15 < 2 * np.pi / LAMBDA * a < 25  # k·a ≈ 20
    assert run_job(qtbot, page, page.run_button, "field") == "result"
    assert page.amp_view.has_image and page.phase_view.has_image
    assert page.status.property("kind") == "info"

    # the pictures are |f|/max and arg f of the field of the three points on the sphere
    amp, phase = page.amplitude, page.phase
    n_lat, n_lon = amp.shape
    assert n_lon == 2 * n_lat
    colat = (np.arange(n_lat) + 0.5) * np.pi / n_lat
    lon = 2 * np.pi * np.arange(n_lon) / n_lon
    th, ph = np.meshgrid(colat, lon, indexing="ij")
    dirs = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    ref = direct_field(page.obj, 5.0e-6 * dirs, wavelength_m=LAMBDA)
    ref_amp = np.abs(ref) / np.abs(ref).max()
    np.testing.assert_allclose(amp, ref_amp, atol=1e-5)
    dphi = np.angle(np.exp(1j * (2 * np.pi * phase.astype(np.float64) - np.pi - np.angle(ref))))
    assert np.abs(dphi[ref_amp > 0.05]).max() < 1e-4

    # Save field… writes the npz and both maps
    out = tmp_path / "field.npz"
    monkeypatch.setattr(
        "hol2lfd_qt.gui.pages.sht.QFileDialog.getSaveFileName", lambda *a, **k: (str(out), "")
    )
    click(qtbot, page.save_button)
    qtbot.waitUntil(lambda: "saved" in page.status.text(), timeout=WAIT_MS)
    assert (tmp_path / "field_amplitude.png").exists()
    assert (tmp_path / "field_phase.png").exists()
    back = load_field_npz(out)
    np.testing.assert_allclose(back.field, page.sph.field)

    # rotating by β = 180° about y turns the map upside down (θ → π − θ, φ → π − φ)
    page.beta.setValue(180.0)
    assert run_job(qtbot, page, page.rotate_button, "rotate") == "result"
    rot = page.amplitude
    shifted = np.roll(amp[::-1, ::-1], n_lon // 2 + 1, axis=1)  # φ → π − φ on the lon grid
    assert np.abs(rot - amp).max() > 0.1  # the object is not symmetric
    np.testing.assert_allclose(rot, shifted, atol=1e-4)
    assert not window.errors


def _spot_x(tile, rows_y, cols_x, y0, band, spot):
    """x' of the brightest spot in the rows with |y' − y0| <= band (centroid ± spot)."""
    sel = np.abs(rows_y - y0) <= band
    prof = tile[sel].astype(np.float64).sum(axis=0)
    c = int(np.argmax(prof))
    near = np.abs(cols_x - cols_x[c]) <= spot
    return float((prof[near] * cols_x[near]).sum() / prof[near].sum())


def test_views_of_three_points_give_a_quilt_whose_spots_follow_parallax(
    qtbot, window, sht, tmp_path
):
    from hol2lfd_qt.quilt import tile_origin

    page = sht
    use_points_csv(qtbot, page, tmp_path)
    page.wavelength.setValue(LAMBDA * 1e9)
    page.radius.setValue(5.0)
    wait_plan(qtbot, page)
    assert run_job(qtbot, page, page.run_button, "field") == "result"
    fov_um, npix, psi = 4.0, 256, 30.0
    page.theta_min.setValue(-30.0)
    page.theta_max.setValue(30.0)
    page.cols.setValue(4)
    page.rows.setValue(2)
    page.aperture.setValue(psi)
    page.fov.setValue(fov_um)
    page.pixels.setValue(npix)
    shown = []
    page.view_done.connect(lambda i, img: shown.append(i))
    assert run_job(qtbot, page, page.views_button, "views") == "result"
    assert shown == list(range(8))  # each view was shown as it came
    assert page.live_view.has_image

    # the quilt is on the Quilt page, as a sweep's would be
    quilt_page = window.pages["quilt"]
    lay = window.model.layout
    assert window.model.quilt is not None and (lay.cols, lay.rows) == (4, 2)
    assert quilt_page.view.has_image and "4 × 2 views" in quilt_page.info.text()
    assert quilt_page.save_button.isEnabled()

    # spots in each tile: the view (npix² over fov) is letterboxed into the tile
    quilt = window.model.quilt[:, :, 0]
    tw, th = lay.tile_width, lay.tile_height
    scale = min(tw / npix, th / npix)
    nw = round(npix * scale)
    ox, oy = (tw - nw) // 2, (th - nw) // 2
    px = fov_um / npix
    cols_x = (((np.arange(tw) - ox) + 0.5) / scale - 0.5 - npix // 2) * px
    rows_y = (npix // 2 - (((np.arange(th) - oy) + 0.5) / scale - 0.5)) * px
    spot = LAMBDA * 1e6 / (2 * np.sin(np.radians(psi)))  # 0.5 µm
    angles = np.linspace(-30.0, 30.0, 8)
    measured = np.zeros((8, 3))
    for i in range(len(angles)):
        x0, y0 = tile_origin(i, lay)
        tile = quilt[y0 : y0 + th, x0 : x0 + tw]
        for j, (_x, y, _z) in enumerate(POINTS_UM):
            measured[i, j] = _spot_x(tile, rows_y, cols_x, y, 0.3, spot)
    t = np.radians(angles)[:, None]
    expected = POINTS_UM[:, 0] * np.cos(t) - POINTS_UM[:, 2] * np.sin(t)
    # coarse: within a third of the diffraction-limited spot
    assert np.abs(measured - expected).max() < spot / 3, (measured, expected)
    # parallax has the sign of depth: the point behind moves right, the front one left
    assert measured[-1, 0] - measured[0, 0] > 0.5 and measured[-1, 2] - measured[0, 2] < -0.5

    # the virtual lens of the Quilt page works on this quilt
    window.show_page("quilt")
    quilt_page.lens_slider.setValue(50)
    qtbot.waitUntil(
        lambda: quilt_page.lens_renders > 0 and quilt_page._lens_worker is None, timeout=WAIT_MS
    )
    assert not window.errors

    # Re-assemble at another size re-assembles these SHT views (not a sweep result)
    before = window.model.quilt
    quilt_page.width_spin.setValue(800)
    quilt_page.height_spin.setValue(400)
    qtbot.mouseClick(quilt_page.reassemble_button, Qt.LeftButton)
    qtbot.waitUntil(lambda: window.model.quilt is not before, timeout=WAIT_MS)
    assert window.model.quilt.shape[:2] == (400, 800) and window.model.quilt_source == "sht"
    assert (window.model.layout.cols, window.model.layout.rows) == (4, 2)
    assert not window.errors


def test_cancel_stops_views_and_field(qtbot, window, sht, monkeypatch, after_cancel):
    import hol2lfd_qt.gui.pages.sht as sht_module

    monkeypatch.setattr(
        sht_module, "views_and_quilt", after_cancel.wrap(sht_module.views_and_quilt)
    )
    page = sht
    page.source.setCurrentIndex(page.source.findData("three"))
    page.size.setValue(1.6)
    page.radius.setValue(5.0)
    wait_plan(qtbot, page)
    # Esc (the window's cancel) right after Run: cancelled, no field
    with qtbot.waitSignal(page.finished, timeout=WAIT_MS) as blocker:
        click(qtbot, page.run_button)
        window.cancel_action.trigger()
    assert blocker.args == ["field", "cancelled"]
    assert page.sph is None and not page.save_button.isEnabled()
    assert "cancelled" in page.status.text()

    assert run_job(qtbot, page, page.run_button, "field") == "result"
    page.cols.setValue(8)
    page.rows.setValue(6)
    page.pixels.setValue(2048)  # ~48 × 0.1 s of FFTs: time to cancel
    with qtbot.waitSignal(page.finished, timeout=WAIT_MS) as blocker:
        click(qtbot, page.views_button)
        qtbot.waitUntil(lambda: page.views_received >= 1, timeout=WAIT_MS)
        click(qtbot, page.cancel_button)
    assert blocker.args == ["views", "cancelled"]
    assert page.views_received < 48
    assert after_cancel.stages.count("view") <= 1  # stops within one view
    assert window.model.quilt is None
    assert "cancelled" in page.status.text() and "no quilt" in page.status.text()
    assert page.views_button.isEnabled() and page.run_button.isEnabled()
    assert not window.errors


def test_fields_persist_between_sessions(qtbot):
    from hol2lfd_qt.gui.main_window import MainWindow

    win = MainWindow()
    qtbot.addWidget(win)
    page = win.pages["sht"]
    page.radius.setValue(7.25)
    page.kernel.setCurrentIndex(page.kernel.findData("sando"))
    page.cols.setValue(5)
    win.close()
    again = MainWindow()
    qtbot.addWidget(again)
    page = again.pages["sht"]
    assert page.radius.value() == 7.25 and page.cols.value() == 5
    assert page.kernel.currentData() == "sando"
    qtbot.waitUntil(
        lambda: (
            not page._timer.isActive()
            and page._obj_worker is None
            and page.current_plan is not None
        ),
        timeout=WAIT_MS,
    )
    assert "Sando" in page.plan_label.text() and "kernel sando" in page.plan_label.text()
    again.close()
