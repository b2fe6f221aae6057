"""The Parameters page is made from the one parameter table (issue 21, 2): each sweep
field's spin box has the table's bounds (the CLI's and the preset checker's), its help as
the tooltip (the ``--help`` line), and a field added to the table appears on the page.

The CLI/preset half of the "added field" test is core's (tests/app)."""

from __future__ import annotations

import pytest
from PySide6.QtWidgets import QAbstractSpinBox, QFormLayout, QLabel

from hol2lfd_qt.app import fields as table
from hol2lfd_qt.app.fields import Field, flag_help, spin_range

pytestmark = pytest.mark.gui


@pytest.fixture
def params_page(qtbot):
    from hol2lfd_qt.gui.models import SessionModel
    from hol2lfd_qt.gui.pages.params import ParamsPage
    from hol2lfd_qt.gui.settings import Settings
    from hol2lfd_qt.gui.workers import WorkerPool

    def make():
        pool = WorkerPool()
        page = ParamsPage(SessionModel(), pool, Settings())
        qtbot.addWidget(page)
        return page

    return make


def form_label(page, widget) -> str:
    """The text of the form row label beside ``widget`` (or its row's layout)."""
    for form in page.findChildren(QFormLayout):
        for r in range(form.rowCount()):
            item = form.itemAt(r, QFormLayout.ItemRole.FieldRole)
            if item is None:
                continue
            inside = item.widget() is widget or (
                item.layout() is not None
                and any(item.layout().itemAt(i).widget() is widget
                        for i in range(item.layout().count()))
            )  # fmt: skip
            if inside:
                lab = form.itemAt(r, QFormLayout.ItemRole.LabelRole)
                return lab.widget().text() if lab is not None else ""
    return ""


def test_every_number_field_has_the_tables_bounds_and_help(params_page):
    page = params_page()
    seen = 0
    for f in table.SWEEP_FIELDS:
        lo, hi, _step, _dec = spin_range(f.name)
        factor = 1e3 if f.name == "distance_m" else 1.0  # the page shows z in mm
        for w in page.fields[f.name]:
            assert w.toolTip() == flag_help(f)
            if isinstance(w, QAbstractSpinBox):
                assert (w.minimum(), w.maximum()) == pytest.approx((lo * factor, hi * factor))
                seen += 1
    assert seen >= 8  # z, θ ×2, φ ×2, cols, rows, ψ
    # the bounds the old page had its own copies of: ψ < 89 (was 80), cols ≤ 256 (was 64)
    assert page.aperture.maximum() == pytest.approx(88.99)
    assert page.cols.maximum() == 256
    # typing past a bound is refused by the box, as the CLI refuses it
    page.theta_max.setValue(120)
    assert page.theta_max.value() == pytest.approx(88.99)


def test_a_field_added_to_the_table_appears_with_its_bounds(params_page, monkeypatch):
    import hol2lfd_qt.optics.fields as base

    new = Field(
        "focus_gain",
        "float",
        1.5,
        label="Focus gain",
        help="a gain applied at focus (test field)",
        lo=0.5,
        hi=4.0,
        hi_open=True,
        flag="--focus-gain",
        step=0.1,
        decimals=2,
    )
    monkeypatch.setattr(table, "SWEEP_FIELDS", (*table.SWEEP_FIELDS, new))
    monkeypatch.setattr(base, "SWEEP_FIELDS", (*base.SWEEP_FIELDS, new))
    monkeypatch.setitem(base.FIELDS, "focus_gain", new)
    page = params_page()
    (w,) = page.fields["focus_gain"]
    assert w.objectName() == "focus_gain"
    assert (w.minimum(), w.maximum()) == pytest.approx((0.5, 3.99))  # hi open: one step in
    assert spin_range("focus_gain")[:2] == pytest.approx((0.5, 3.99))
    assert w.value() == pytest.approx(1.5)
    assert w.toolTip() == flag_help(new) and "0.5 <= x < 4" in w.toolTip()
    assert form_label(page, w) == "Focus gain:"
    assert w.isVisibleTo(page) or not page.isVisible()
    assert any(lab.text() == "Focus gain:" for lab in page.findChildren(QLabel))
