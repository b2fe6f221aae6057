"""The CTC's Bjontegaard deltas (ctc/bd.py) against closed forms and the independent
computation: the cubic always, MATLAB's basic solution below four points, refusals."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.ctc import bd

from . import bjontegaard_independent as indep

R = np.array([0.3, 0.75, 1.5, 3, 6, 12])


def test_closed_forms_of_both_deltas():
    lr = np.log(R)
    d = 30 + 4 * lr - 0.3 * lr**2 + 0.02 * lr**3  # exactly cubic in ln(rate)
    assert bd.bd_delta(R, d, R, d + 0.75) == pytest.approx(0.75, abs=1e-12)
    # the same quality at 0.8 x the rate: -20 %, whatever the curve
    assert bd.bd_rate(R, d, 0.8 * R, d) == pytest.approx(-20.0, abs=1e-9)
    assert bd.bd_rate(R, d, 2 * R, d) == pytest.approx(100.0, abs=1e-9)


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_against_the_independent_computation(n):
    rng = np.random.default_rng(n)
    r1, r2 = np.sort(rng.uniform(0.1, 10, n)), np.sort(rng.uniform(0.1, 10, n))
    d1 = 30 + 5 * np.log(r1) + rng.normal(0, 0.4, n)
    d2 = 31 + 5 * np.log(r2) + rng.normal(0, 0.4, n)
    assert bd.bd_delta(r1, d1, r2, d2) == pytest.approx(indep.bd_psnr(r1, d1, r2, d2), abs=1e-11)
    assert bd.bd_rate(r1, d1, r2, d2) == pytest.approx(indep.bd_rate(r1, d1, r2, d2), abs=1e-8)


def test_below_four_points_the_cubic_is_matlabs_basic_solution():
    x, y = np.log([0.3, 1.5, 6]), np.array([30.0, 35.0, 41.0])
    p = bd.ctc_polyfit(x, y)
    assert p.size == 4 and np.count_nonzero(p) == 3  # a cubic, one coefficient zero
    assert np.polyval(p, x) == pytest.approx(y, abs=1e-12)  # through the three points
    assert "not unique" in bd.fit_note(3, 6) and bd.fit_note(4, 6) == "cubic"


def test_refusals_say_why_and_print_nothing(capfd):
    got = bd.bd_both([1, 2, 4, 8], [0.9, 0.99, 1.0, 1.0], [1, 2, 4, 8], [0.91, 0.995, 1, 1])
    assert got["bd"] is not None and got["bd_rate_percent"] is None
    assert "a value repeats along the curve" in got["refused_bd_rate"]
    far = bd.bd_both([1, 2], [30, 31], [10, 20], [30, 31])
    assert (
        far["bd"] is None
        and "rate ranges do not overlap (1..2 and 10..20 bpp)" in far["refused_bd"]
    )
    one = bd.bd_both([1], [30], [1, 2], [30, 31])
    assert "at least 2 rate points" in one["refused_bd"]
    inf = bd.bd_both([1, 2, 4], [30, 31, np.inf], [1, 2, 4], [30, 31, 32])
    assert "must be finite" in inf["refused_bd"]
    assert capfd.readouterr().err == ""


def test_the_mean_of_the_per_view_table_is_the_fit_of_the_mean_curve():
    rng = np.random.default_rng(5)
    nv, rates = 7, [4.0, 8.0, 16.0, 32.0]

    def curve(shift):
        v = [[[30 + shift + 3 * np.log(r) + rng.normal(0, 0.3) for r in rates]] for _ in range(nv)]
        mean = [[float(np.mean([v[i][0][j] for i in range(nv)])) for j in range(len(rates))]]
        return {"rates_bpp": rates, "psnr": mean, "views": {"psnr": v},
                "view_labels": [str(i) for i in range(nv)]}  # fmt: skip

    a, t = curve(0.0), curve(0.5)
    tab = bd.bd_tables(a, t, ["Y"], metrics=("psnr",))
    per = [r["bd"] for r in tab["views"]]
    assert len(per) == nv
    assert tab["mean"][0]["bd"] == pytest.approx(np.mean(per), abs=1e-12)
    assert tab["views_summary"][0]["bd_mean"] == pytest.approx(np.mean(per), abs=1e-15)
