"""The fast engine's perspective history: ``forget_history`` gives a fresh engine's bytes.

A kept engine grows its perspective work arrays to the widest window it has computed, so
its views of a narrower sweep differ from a fresh engine's. After ``forget_history`` the
views of each next sweep are a fresh engine's to the bit, while the kept arrays whose
keys the new plans ask for again (T_res, the y spectrum) are reused, not recomputed. An
engine kept across many sweeps keeps the T_res of two grids per colour and the
orthographic column passes of two ψ, not one per value seen.
"""

from __future__ import annotations

import numpy as np
import pytest
from tests.points_preset import points_config

from hol2lfd_qt.optics.engines.fast import FastEngine
from hol2lfd_qt.optics.engines.perspective_plan import residual_transfer
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.synth.points import PointSource, point_cloud_hologram, scaled_distance

N = 512
P = 0.4e-6
Z = scaled_distance(N)
#: (θ range, ψ) of successive sweeps: wide, narrower (smaller grids at 512², ψ 4°), the
#: first again, another ψ
SWEEPS = [((-20.0, 20.0), 4.0), ((-10.0, 10.0), 4.0), ((-20.0, 20.0), 4.0), ((-10.0, 10.0), 5.0)]


@pytest.fixture(scope="module")
def holo():
    pts = [PointSource(x * N * P, y * N * P, Z) for x, y in ((0, 0), (0.3, -0.2), (-0.35, 0.3))]
    return point_cloud_hologram(pts, shape=(N, N))


def config():
    return points_config(P)


def sweep_views(engine, h_range, psi):
    sp = SweepParams(distance_m=Z, h_range_deg=h_range, cols=3, rows=1, aperture_deg=psi)
    return [
        engine.view_image(h_angle_deg=th, v_angle_deg=ph, aperture_deg=psi).image
        for th, ph in sp.angles_deg()
    ]


def test_after_forget_history_each_sweep_is_a_fresh_engines_to_the_bit(holo, monkeypatch):
    import hol2lfd_qt.optics.engines.perspective as persp

    built = []

    def counting(*args, **kw):
        built.append(args[0])
        return residual_transfer(*args, **kw)

    monkeypatch.setattr(persp, "residual_transfer", counting)
    kept = FastEngine(holo, config(), distance_m=Z)
    grown = FastEngine(holo, config(), distance_m=Z)  # never forgets: the probe
    differs, kept_builds = False, []
    for h_range, psi in SWEEPS:
        kept.forget_history()
        before = len(built)
        got = sweep_views(kept, h_range, psi)
        kept_builds.append(len(built) - before)
        want = sweep_views(FastEngine(holo, config(), distance_m=Z), h_range, psi)
        for a, b in zip(got, want, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a.view(np.uint32), b.view(np.uint32))
        old = sweep_views(grown, h_range, psi)
        differs |= any(not np.array_equal(a, b) for a, b in zip(old, want, strict=True))
    assert differs  # without forgetting, a narrower sweep after a wide one differs
    # T_res once per colour and grid: the first sweep's grids again at its return are kept
    assert kept_builds[0] == 3 and kept_builds[2] == 0, kept_builds


def test_the_centred_residual_transfer_is_the_shifted_one_to_the_bit():
    for shape in ((64, 48), (63, 49), (1, 7)):
        a = np.fft.fftshift(residual_transfer(shape, (P, P), wavelength_m=532e-9, distance_m=Z))
        b = residual_transfer(shape, (P, P), wavelength_m=532e-9, distance_m=Z, centred=True)
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def test_a_kept_engine_keeps_two_residual_transfer_grids_per_colour(holo):
    """Many ψ in a row (a slider dragged in live mode) on one engine: the cache holds the
    T_res of the last two grids of each colour, not one per grid seen."""
    engine = FastEngine(holo, config(), distance_m=Z)

    def grids() -> dict:
        out: dict[int, set] = {}
        for key in engine.cache.keys():
            if key[0] == "tres":
                out.setdefault(key[1], set()).add(key[2])
        return out

    seen: dict[int, set] = {}
    for psi in (3.0, 4.0, 4.5, 5.0, 6.0):
        engine.forget_history()
        sweep_views(engine, (-10.0, 10.0), psi)
        for c, shapes in grids().items():
            seen.setdefault(c, set()).update(shapes)
    assert len(seen[0]) >= 3  # red went through three grids at 512² …
    assert all(len(v) <= 2 for v in grids().values()), grids()  # … two are kept


def test_an_orthographic_engine_keeps_the_column_passes_of_two_apertures(holo):
    """ψ changed again and again on one engine (the live quilt keeps the orthographic
    engine): the column passes of the last two ψ stay, the older ones go, and the views
    of a dropped ψ computed again are the same bytes."""
    engine = FastEngine(holo, config(), distance_m=Z)

    def views(psi):
        sp = SweepParams(distance_m=Z, h_range_deg=(-5, 5), cols=2, rows=1, aperture_deg=psi)
        return [
            engine.view_image(
                h_angle_deg=th, v_angle_deg=ph, aperture_deg=psi, view="orthographic"
            ).image
            for th, ph in sp.angles_deg()
        ]

    first = views(3.0)
    for psi in (4.0, 5.0, 6.0):
        views(psi)
    kept = {key[3] for key in engine.cache.keys() if key[0] == "cols"}
    assert kept == {5.0, 6.0}
    again = views(3.0)  # its passes computed anew
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert {key[3] for key in engine.cache.keys() if key[0] == "cols"} == {6.0, 3.0}
