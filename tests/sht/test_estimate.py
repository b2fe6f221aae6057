"""The run estimate (issue 26, 5): its terms, the probe's cache, and (slow) the 2x band."""

from __future__ import annotations

import json
import logging
import time

import numpy as np
import pytest

from hol2lfd_qt.sht import estimate as es
from hol2lfd_qt.sht.field import compute_spherical_field, plan
from hol2lfd_qt.sht.objects import PointCloud, VoxelObject

#: Round constants: every term's seconds can be worked by hand.
C = {
    "fixed": 0.01,
    "first_run": 0.5,
    "first_run_bytes": 1e8,
    "grid": 1e-8,
    "sht": 1e-9,
    "direct": 2e-8,
    "nufft3_cells": 1e-8,
    "nufft3_pts": 1e-6,
    "nufft2_cells": 1e-8,
    "nufft2_pts": 1e-6,
}


@pytest.fixture
def fresh_cache(monkeypatch, tmp_path):
    """No constants in memory or on disk and no first run seen, the probe counted."""
    monkeypatch.setattr(es, "cache_path", lambda: tmp_path / "sht_estimate.json")
    monkeypatch.setattr(es, "_cache", {})
    monkeypatch.setattr(es, "_runs_seen", set())
    monkeypatch.delenv("HOL2LFD_SHT_NO_PROBE", raising=False)
    calls = []

    def fake_probe(backend):
        calls.append(backend)
        return dict(C)

    monkeypatch.setattr(es, "probe", fake_probe)
    return calls


def test_terms_add_up_to_hand_worked_seconds(monkeypatch):
    monkeypatch.setattr(es, "_runs_seen", set())
    e = es.estimate(100, n_sources=1000, constants=C)
    n_grid = 101 * 201
    want = {
        "fixed": 0.01,
        "first run": 0.5,
        "grid": 1e-8 * n_grid,
        "sht": 1e-9 * 101**3,
        "spectrum": 2e-8 * 1000 * n_grid,
    }
    assert dict(e.terms) == pytest.approx(want)
    assert e.seconds == pytest.approx(sum(want.values()))
    assert e.spectrum == "direct sums" and e.n_grid == n_grid
    # after a run in this process its first-run cost is not counted again
    es.note_run("ducc0")
    again = es.estimate(100, n_sources=1000, constants=C)
    assert "first run" not in dict(again.terms)
    assert again.seconds == pytest.approx(e.seconds - 0.5)


def test_monotone_in_lmax_and_points():
    for kw in (
        dict(),
        dict(voxels=True, voxel_shape=(40, 40, 40)),
        dict(ka=50.0, spectrum_method="nufft"),
    ):
        by_l = [es.estimate(lm, n_sources=500, constants=C, **kw) for lm in (8, 64, 256, 1024)]
        assert all(a.seconds < b.seconds for a, b in zip(by_l, by_l[1:], strict=False))
        assert all(a.memory_bytes < b.memory_bytes for a, b in zip(by_l, by_l[1:], strict=False))
        by_n = [es.estimate(128, n_sources=n, constants=C, **kw) for n in (10, 1000, 100_000)]
        assert all(a.seconds <= b.seconds for a, b in zip(by_n, by_n[1:], strict=False))
    pts = [es.estimate(128, n_sources=n, constants=C) for n in (10, 1000, 100_000)]
    assert pts[0].seconds < pts[1].seconds < pts[2].seconds


def test_the_spectrum_term_follows_the_method_the_run_picks():
    # a small object with many points: the run takes the point NUFFT, and so does the estimate
    e = es.estimate(200, n_sources=50_000, ka=40.0, constants=C)
    assert e.spectrum == "point NUFFT"
    cells = (2.4 * 40.0) ** 3
    n_grid = 201 * 401
    assert dict(e.terms)["spectrum"] == pytest.approx(1e-8 * cells + 1e-6 * (50_000 + n_grid))
    assert es.estimate(200, n_sources=50_000, ka=40.0, spectrum_method="direct", constants=C).spectrum == "direct sums"  # fmt: skip
    v = es.estimate(100, n_sources=9000, voxels=True, voxel_shape=(30, 30, 30), constants=C)
    assert v.spectrum == "voxel NUFFT"
    assert dict(v.terms)["spectrum"] == pytest.approx(1e-8 * 27000 + 1e-6 * 101 * 201)


def test_plan_says_it_is_an_estimate_and_from_what(fresh_cache):
    pc = PointCloud(np.array([[0.0, 0.0, 1e-6], [0.5e-6, 0.0, 0.0]]), np.ones(2))
    pl = plan(pc, wavelength_m=0.5e-6, radius_m=4e-6)
    line = pl.describe()
    assert "estimated about" in line and "direct sums of 2 sources" in line
    assert "from a timing probe of this computer" in line
    vo = VoxelObject(np.ones((4, 4, 4), complex), pitch_m=0.25e-6)
    assert plan(vo, wavelength_m=0.5e-6, radius_m=4e-6).estimate.spectrum == "voxel NUFFT"


def test_probe_cached_keyed_and_reused(fresh_cache, tmp_path, monkeypatch):
    monkeypatch.setattr(es, "cache_path", lambda: tmp_path / "sht_estimate.json")
    c1, basis = es.machine_constants("ducc0")
    assert basis == "from a timing probe of this computer" and c1 == C and fresh_cache == ["ducc0"]
    data = json.loads((tmp_path / "sht_estimate.json").read_text())
    key = es.cache_key("ducc0")
    assert list(data) == [key]
    for part in ("numpy", "ducc0", "python", "cpus", "|ducc0"):
        assert part in key
    assert "pyshtools" in es.cache_key("pyshtools") and es.cache_key("pyshtools") != key
    # a new process (nothing in memory) reads the file instead of probing again
    monkeypatch.setattr(es, "_cache", {})
    c2, _ = es.machine_constants("ducc0")
    assert c2 == C and fresh_cache == ["ducc0"]
    # another backend, or another library version, is probed anew
    es.machine_constants("pyshtools-fortran")
    assert fresh_cache == ["ducc0", "pyshtools-fortran"]
    monkeypatch.setattr(es, "_cache", {})
    monkeypatch.setattr(es, "cache_key", lambda backend: "another machine|" + backend)
    es.machine_constants("ducc0")
    assert fresh_cache == ["ducc0", "pyshtools-fortran", "ducc0"]


def test_a_corrupt_cache_file_is_ignored_with_one_warning(
    fresh_cache, tmp_path, monkeypatch, caplog
):
    path = tmp_path / "sht_estimate.json"
    path.write_text("{not json", encoding="utf-8")
    monkeypatch.setattr(es, "cache_path", lambda: path)
    with caplog.at_level(logging.WARNING, logger=es.__name__):
        consts, basis = es.machine_constants("ducc0")
    msgs = [r.getMessage() for r in caplog.records]
    assert len(msgs) == 1 and "\n" not in msgs[0] and str(path) in msgs[0]
    assert consts == C and fresh_cache == ["ducc0"]
    # the file is rewritten whole and valid
    assert json.loads(path.read_text())[es.cache_key("ducc0")] == C
    # an entry with a bad value is not used either
    path.write_text(json.dumps({es.cache_key("ducc0"): {**C, "sht": "fast"}}), encoding="utf-8")
    monkeypatch.setattr(es, "_cache", {})
    es.machine_constants("ducc0")
    assert fresh_cache == ["ducc0", "ducc0"]


def test_a_failing_probe_falls_back_to_the_built_in_figures_and_says_so(monkeypatch, tmp_path):
    monkeypatch.setattr(es, "_cache", {})
    monkeypatch.setattr(es, "cache_path", lambda: tmp_path / "c.json")
    monkeypatch.delenv("HOL2LFD_SHT_NO_PROBE", raising=False)

    def broken(backend):
        raise RuntimeError("no ducc0")

    monkeypatch.setattr(es, "probe", broken)
    consts, basis = es.machine_constants("ducc0")
    assert consts == es.BUILTIN and "built-in" in basis
    assert not (tmp_path / "c.json").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    "kind, lmax, n",
    [("points", 64, 5), ("points", 160, 1000), ("points", 512, 3), ("voxels", 150, 0)],
)
def test_the_estimate_is_within_2x_of_real_runs(kind, lmax, n):
    """Real sizes against the probe of this machine (a loaded machine can break the band)."""
    lam = 0.5e-6
    rng = np.random.default_rng(1)
    if kind == "points":
        a = lmax * lam / (2 * np.pi) * 0.6
        p = rng.normal(size=(n, 3))
        obj = PointCloud(p * a / np.linalg.norm(p, axis=1).max(), np.ones(n))
    else:
        obj = VoxelObject(rng.standard_normal((40, 40, 40)) + 0j, pitch_m=lam / 2)
    kw = dict(wavelength_m=lam, radius_m=4 * 40 * lam, lmax=lmax)
    compute_spherical_field(PointCloud([[0, 0, 1e-7]], [1.0]), **kw | {"lmax": 8})  # warm
    est = plan(obj, **kw).estimate
    t = time.perf_counter()
    compute_spherical_field(obj, **kw)
    took = time.perf_counter() - t
    assert 0.5 <= took / est.seconds <= 2.0, (est.describe(), took)
