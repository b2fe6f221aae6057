"""Memory limits of the engines: the reference engine refuses, before any work, a view
whose arrays do not fit, naming what it needs; the estimate is an upper bound of what a
view really allocates."""

from __future__ import annotations

import tracemalloc

import pytest

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines.reference import ReferenceEngine
from hol2lfd_qt.optics.kernels import cache
from hol2lfd_qt.progress import drive
from hol2lfd_qt.synth.points import PointSource, point_cloud_hologram

WL = (640e-9, 532e-9, 473e-9)


def engine(n=128, zero_pad=True):
    h = point_cloud_hologram(
        [PointSource(0, 0, 1e-4)], shape=(n, n), pitch_m=1e-6, wavelengths_m=WL
    )
    cfg = NRSHConfig(name="t", wlen=WL, pixel_pitch=(1e-6,), zero_pad=zero_pad, apod=True)
    return ReferenceEngine(h, cfg, distance_m=1e-4)


@pytest.mark.parametrize("view", ["perspective", "orthographic", "nrsh-orthographic"])
def test_reference_refuses_before_any_work_naming_the_memory(monkeypatch, view):
    eng = engine()
    need = eng.memory_needed(view)
    monkeypatch.setattr(cache, "available_bytes", lambda: need - 1)
    events = []
    gen = eng.iter_view_image(h_angle_deg=0, v_angle_deg=0, aperture_deg=6, view=view)
    with pytest.raises(
        ParameterError, match=r"engine: the reference engine needs .* GiB.*available"
    ):
        drive(gen, events.append)
    assert events == []  # not one FFT step
    monkeypatch.setattr(cache, "available_bytes", lambda: need)
    assert drive(eng.iter_view_image(h_angle_deg=0, v_angle_deg=0, aperture_deg=6, view=view))


@pytest.mark.parametrize("view", ["perspective", "orthographic", "nrsh-orthographic"])
@pytest.mark.parametrize("zero_pad", [True, False])
def test_the_estimate_bounds_what_a_view_allocates(view, zero_pad):
    eng = engine(n=512, zero_pad=zero_pad)
    cache.TRANSFER.clear()  # the transfer function is built inside the view, as at first
    tracemalloc.start()
    drive(eng.iter_view_image(h_angle_deg=0, v_angle_deg=0, aperture_deg=6, view=view))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak <= eng.memory_needed(view)
    # and it is not wildly above (within 3x), so a refusal is not a false alarm
    assert eng.memory_needed(view) < 3 * peak


def test_16k_rgb_needs_more_than_a_24_gib_machine_has():
    class Big:
        shape, channels = (16384, 16384), 3

    eng = engine()
    eng.hologram = Big()
    assert eng.memory_needed("perspective") > 20 * 2**30


def _two_points():
    """A 160 × 192 RGB hologram of two points 100–120 µm away, and its config."""
    h = point_cloud_hologram(
        [PointSource(2e-5, -1e-5, 1e-4), PointSource(-3e-5, 2e-5, 1.2e-4)],
        shape=(160, 192),
        pitch_m=1e-6,
        wavelengths_m=WL,
    )
    return h, NRSHConfig(name="t", wlen=WL, pixel_pitch=(1e-6,), zero_pad=True, apod=True)


def test_orthographic_views_without_kept_y_spectra_are_the_same(monkeypatch):
    """A cache too small for the y-spectra (16K holograms) makes the column pass
    transform the padded columns in chunks: the same views."""
    import numpy as np

    from hol2lfd_qt.optics.engines import orthographic
    from hol2lfd_qt.optics.engines.fast import FastEngine

    h, cfg = _two_points()
    monkeypatch.setattr(orthographic, "_CCHUNK", 50)  # chunks that do not divide the width
    kw = dict(h_angle_deg=5, v_angle_deg=2, aperture_deg=8, view="orthographic")
    big = FastEngine(h, cfg, distance_m=1e-4)
    small = FastEngine(h, cfg, distance_m=1e-4, cache_bytes=2 * 160 * 384 * 8)
    assert big.ortho.keeps_yspectra() and not small.ortho.keeps_yspectra()
    a = big.view_image(**kw).image
    b = small.view_image(**kw).image
    assert not any(k[0] == "yspec" for k in small.cache.keys())
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-6 * float(a.max()))


def test_orthographic_row_blocks_give_the_same_views(monkeypatch):
    """The row pass in small blocks (work arrays of _RBLOCK rows per thread, shared by the
    colours) gives the views of one block per thread's share (to float rounding: the FFT
    library vectorises over the rows of a batch)."""
    import numpy as np

    from hol2lfd_qt.optics.engines import orthographic
    from hol2lfd_qt.optics.engines.fast import FastEngine

    h, cfg = _two_points()
    views = [
        dict(h_angle_deg=t, v_angle_deg=1, aperture_deg=6, view="orthographic") for t in (-5, 3)
    ]
    monkeypatch.setattr(orthographic, "_RBLOCK", 10**6)
    whole = [FastEngine(h, cfg, distance_m=1e-4).view_image(**kw).image for kw in views]
    monkeypatch.setattr(orthographic, "_RBLOCK", 7)  # blocks that do not divide the rows
    eng = FastEngine(h, cfg, distance_m=1e-4)
    blocks = [eng.view_image(**kw).image for kw in views]
    for a, b in zip(whole, blocks, strict=True):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-6 * float(a.max()))
    assert not any(k[0] == "obuf" and len(k) > 2 for k in eng.cache.keys())
