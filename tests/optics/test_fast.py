"""The fast engine against the reference engine: "the same picture" (DESIGN.md §5).

Scaled thesis geometry at 512² (z = 1.7 mm × 512/4096, ψ = 6°, θ up to ±20°), BCOM
wavelengths, the dices4k config switches (zero padding, Hann apodisation). The scene has
points in focus at several lateral positions (centre, middle, near the field edge and near
a corner) and points in front of and behind the focus. Comparisons are on intensity before
clipping, area-averaged to a 64 × 64 tile grid (NCC), point positions in metres against one
tile pixel, and spot widths on the fast engine's own grid.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.points_preset import points_config

from hol2lfd_qt.errors import ApertureOutOfBounds, Cancelled, ParameterError
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines import get_engine
from hol2lfd_qt.optics.engines.fast import FastEngine, bin_to_grid, residual_transfer
from hol2lfd_qt.optics.engines.reference import ReferenceEngine
from hol2lfd_qt.progress import CancelToken
from hol2lfd_qt.synth.points import PointSource, point_cloud_hologram, scaled_distance

N = 512
P = 0.4e-6
L = N * P
Z = scaled_distance(N)  # 0.2125 mm
PSI = 6.0
TILE = 64
TILE_M = L / TILE  # one tile pixel, metres

#: (x, y, depth) of the scene's points, in units of (L, L, Z)
IN_FOCUS = [(0.0, 0.0), (0.3, 0.25), (-0.40, -0.05), (0.42, -0.40), (-0.22, 0.40)]
OFF_FOCUS = [(-0.12, -0.30, 0.8), (0.14, -0.12, 1.25)]


def cfg(**kw) -> NRSHConfig:
    return points_config(P, **kw)


@pytest.fixture(scope="module")
def holo():
    pts = [PointSource(x * L, y * L, Z) for x, y in IN_FOCUS]
    pts += [PointSource(x * L, y * L, d * Z) for x, y, d in OFF_FOCUS]
    return point_cloud_hologram(pts, shape=(N, N))


@pytest.fixture(scope="module")
def engines(holo):
    c = cfg()
    return (
        ReferenceEngine(holo, c, distance_m=Z, float64_phase=True),
        FastEngine(holo, c, distance_m=Z),
    )


def ncc(a: np.ndarray, b: np.ndarray) -> float:
    a = a - a.mean()
    b = b - b.mean()
    return float((a * b).sum() / math.sqrt((a * a).sum() * (b * b).sum()))


def coords(shape, pitch_out):
    """Physical (x, y) of the cell centres of an image covering the hologram region."""
    rows, cols = shape
    x_left = (-N / 2 - 0.5) * P
    y_top = (N / 2 + 0.5) * P
    x = x_left + (np.arange(cols) + 0.5) * pitch_out[0]
    y = y_top - (np.arange(rows) + 0.5) * pitch_out[1]
    return x, y


def spot(inten: np.ndarray, pitch_out, x0: float, y0: float, radius: float):
    """(peak, centroid x, centroid y, rms radius) of the intensity within ``radius`` of
    (x0, y0), background (the window's 10th percentile) removed."""
    x, y = coords(inten.shape, pitch_out)
    xx, yy = np.meshgrid(x, y)
    m = (xx - x0) ** 2 + (yy - y0) ** 2 <= radius**2
    v = inten[m]
    v = np.clip(v - np.percentile(v, 10), 0, None)
    s = v.sum()
    cx = float((v * xx[m]).sum() / s)
    cy = float((v * yy[m]).sum() / s)
    r = math.sqrt(float((v * ((xx[m] - cx) ** 2 + (yy[m] - cy) ** 2)).sum() / s))
    return float(inten[m].max()), cx, cy, r


def render(engines, theta, view, *, psi=PSI):
    ref, fast = engines
    r = ref.view_image(h_angle_deg=theta, v_angle_deg=0.0, aperture_deg=psi, view=view)
    f = fast.view_image(h_angle_deg=theta, v_angle_deg=0.0, aperture_deg=psi, view=view)
    return (
        r.image.astype(np.float64) ** 2,
        r.pitch_m,
        f.image.astype(np.float64) ** 2,
        f.pitch_m,
    )


def expected_position(view, theta, x_s, y_s, depth, holo):
    """Where the geometry puts a point (NRSH_PORT.md / DESIGN.md §5)."""
    if view == "orthographic":
        return x_s + (depth - Z) * math.tan(math.radians(theta)), y_s
    win = FastEngine(holo, cfg(), distance_m=Z).window(
        h_angle_deg=theta, v_angle_deg=0, aperture_deg=PSI
    )
    xc = ((win.first_col + win.last_col) / 2 - N / 2) * P
    yc = (N / 2 - (win.first_row + win.last_row) / 2) * P
    return xc * (1 - Z / depth) + x_s * Z / depth, yc * (1 - Z / depth) + y_s * Z / depth


# -- the same picture ------------------------------------------------------------------


@pytest.mark.parametrize("view,limit", [("orthographic", 0.95), ("perspective", 0.9)])
@pytest.mark.parametrize("theta", [-20.0, 0.0, 20.0])
def test_same_picture_ncc(engines, view, limit, theta):
    ri, _, fi, fp = render(engines, theta, view)
    assert fi.shape[0] < N and fi.shape[1] < N  # fewer pixels, same region
    assert fp[0] * fi.shape[1] == pytest.approx(L) and fp[1] * fi.shape[0] == pytest.approx(L)
    rt = bin_to_grid(ri, (TILE, TILE))
    ft = bin_to_grid(fi, (TILE, TILE))
    for c in range(3):
        assert ncc(rt[:, :, c], ft[:, :, c]) >= limit
    # energy over the region agrees too (same scale, not only the same shape)
    assert ft.sum() == pytest.approx(rt.sum(), rel=0.03)


@pytest.mark.parametrize("view", ["orthographic", "perspective"])
@pytest.mark.parametrize("theta", [-20.0, 0.0, 20.0])
def test_point_positions_and_spot_widths(engines, holo, view, theta):
    ri, rp, fi, fp = render(engines, theta, view)
    r_sum, f_sum = ri.sum(axis=2), fi.sum(axis=2)
    # compare on the fast grid for widths (the reference binned onto it)
    r_on_f = bin_to_grid(r_sum, f_sum.shape)
    peak = r_on_f.max()
    seen = 0
    for x, y in IN_FOCUS:
        x0, y0 = expected_position(view, theta, x * L, y * L, Z, holo)
        rad = 4 * TILE_M
        rpk, rx, ry, rw = spot(r_on_f, fp, x0, y0, rad)
        if rpk < 0.2 * peak:  # outside what this aperture sees (both engines agree below)
            fpk = spot(f_sum, fp, x0, y0, rad)[0]
            assert fpk < 0.3 * peak
            continue
        seen += 1
        fpk, fx, fy, fw = spot(f_sum, fp, x0, y0, rad)
        _, rx_full, ry_full, _ = spot(r_sum, rp, x0, y0, rad)
        assert math.hypot(fx - rx_full, fy - ry_full) < TILE_M
        assert math.hypot(rx_full - x0, ry_full - y0) < TILE_M  # the reference is right too
        assert fw == pytest.approx(rw, rel=0.2)
        assert fpk == pytest.approx(rpk, rel=0.2)
    assert seen >= 3


# -- equal to float precision before resampling ----------------------------------------


def test_orthographic_samples_equal_full_size():
    """At integer decimation the sub-band samples are the full-size reconstruction."""
    n = 240
    z = scaled_distance(n)
    pts = [
        PointSource(0.1 * n * P, -0.2 * n * P, z),
        PointSource(-0.3 * n * P, 0.1 * n * P, 1.2 * z),
    ]
    h = point_cloud_hologram(pts, shape=(n, n))
    ref = ReferenceEngine(h, cfg(), distance_m=z, float64_phase=True)
    fast = FastEngine(h, cfg(), distance_m=z)
    m = 3  # padded 480 / 160
    for theta in (-15.0, 10.0):
        r = ref.view_amplitude(
            h_angle_deg=theta, v_angle_deg=2.0, aperture_deg=PSI, view="orthographic"
        )
        for c in range(3):
            u = fast.orthographic_samples(
                c,
                h_angle_deg=theta,
                v_angle_deg=2.0,
                aperture_deg=PSI,
                size=(2 * n // m, 2 * n // m),
                start=(1.0, 1.0),
            )
            got = np.abs(u[: n // m, : n // m])
            want = r[1::m, 1::m, c][: n // m, : n // m]
            err = np.abs(got - want).max() / want.max()
            assert err < 2e-5


def test_no_aperture_is_the_full_reconstruction(engines):
    ref, fast = engines
    for view in ("perspective", "orthographic"):
        r = ref.view_amplitude(h_angle_deg=0, v_angle_deg=0, aperture_deg=0, view=view)
        fv = fast.view_image(h_angle_deg=0, v_angle_deg=0, aperture_deg=0, view=view)
        f = fv.image
        assert f.shape == r.shape and fv.pitch_m == (P, P)
        assert np.abs(f - r).max() / r.max() < 1e-4


def test_residual_transfer_times_fresnel_is_the_asm():
    """T_res · T_quad reproduces the float64 ASM transfer function."""
    from hol2lfd_qt.optics.kernels import propagation as prop

    shape, lam, z = (64, 96), 532e-9, 1e-4
    t_res = residual_transfer(shape, (P, P), wavelength_m=lam, distance_m=z)
    fx = np.fft.fftfreq(shape[1], P)
    fy = np.fft.fftfreq(shape[0], P)
    f2 = fx[None, :] ** 2 + fy[:, None] ** 2
    t_quad = np.exp(-2j * np.pi * z / lam) * np.exp(1j * np.pi * lam * z * f2)
    t = prop.asm_transfer(
        shape, (P, P), wavelength_m=lam, distance_m=z, float64_phase=True, cache=False
    )
    prop_ = f2 < 1 / lam**2
    assert np.abs(t_res * t_quad - t)[prop_].max() < 2e-6
    assert np.all(t_res[~prop_] == 0)


# -- parallax -----------------------------------------------------------------------------


@pytest.mark.parametrize("view", ["orthographic", "perspective"])
def test_parallax_equals_reference_and_is_orthoscopic(engines, holo, view):
    moves = {}
    for theta in (-15.0, 15.0):
        ri, rp, fi, fp = render(engines, theta, view)
        for name, (x, y, d) in zip(("near", "deep"), OFF_FOCUS, strict=True):
            x0, y0 = expected_position(view, theta, x * L, y * L, d * Z, holo)
            rad = 5 * TILE_M
            rx = spot(ri.sum(axis=2), rp, x0, y0, rad)[1]
            fx = spot(fi.sum(axis=2), fp, x0, y0, rad)[1]
            moves.setdefault(name, []).append((rx, fx, x0))
    for name, d in (("near", OFF_FOCUS[0][2]), ("deep", OFF_FOCUS[1][2])):
        (r0, f0, e0), (r1, f1, e1) = moves[name]
        ref_move, fast_move, geo_move = r1 - r0, f1 - f0, e1 - e0
        assert abs(fast_move - ref_move) < TILE_M
        assert abs(ref_move - geo_move) < 1.5 * TILE_M
        # orthoscopic: deeper than the focus moves with the camera (+x), nearer against
        assert np.sign(fast_move) == (1 if d > 1 else -1)
        assert abs(fast_move) > 2 * TILE_M


# -- protocol, errors, cancel ---------------------------------------------------------------


def test_registry_and_sweep_use_the_fast_engine(holo):
    from hol2lfd_qt.optics.params import SweepParams
    from hol2lfd_qt.optics.sweep import run_sweep
    from hol2lfd_qt.progress import drive

    assert get_engine("fast") is FastEngine
    params = SweepParams(
        distance_m=Z,
        h_range_deg=(-10, 10),
        cols=2,
        rows=1,
        aperture_deg=PSI,
        view="orthographic",
        engine="fast",
    )
    res = drive(run_sweep(holo, cfg(), params))
    assert len(res.views) == 2
    for v in res.views:
        assert v.image.min() >= 0 and v.image.max() <= 1 and v.image.shape[0] < N


def test_nrsh_orthographic_and_bad_input(engines):
    _, fast = engines
    with pytest.raises(ParameterError) as err:
        fast.view_amplitude(
            h_angle_deg=0, v_angle_deg=0, aperture_deg=PSI, view="nrsh-orthographic"
        )
    assert err.value.field == "view"
    with pytest.raises(ParameterError):
        fast.view_amplitude(h_angle_deg=0, v_angle_deg=0, aperture_deg=PSI, view="fisheye")
    with pytest.raises(ApertureOutOfBounds):
        fast.view_amplitude(h_angle_deg=40, v_angle_deg=0, aperture_deg=PSI, view="perspective")
    with pytest.raises(ApertureOutOfBounds):
        fast.view_amplitude(h_angle_deg=60, v_angle_deg=0, aperture_deg=PSI, view="orthographic")
    for bad in (0.5, float("nan")):
        with pytest.raises(ParameterError) as err:
            FastEngine(fast.hologram, cfg(), distance_m=Z, oversample=bad)
        assert err.value.field == "oversample"


@pytest.mark.parametrize("threads", [1, 3])
@pytest.mark.parametrize("view", ["perspective", "orthographic"])
def test_cancel_between_fft_steps(holo, threads, view):
    """Cancelled after the first step: the view never completes (whatever the threads
    had finished by then)."""
    fast = FastEngine(holo, cfg(), distance_m=Z)
    fast.threads = threads
    tok = CancelToken()
    gen = fast.iter_view_image(
        h_angle_deg=5, v_angle_deg=0, aperture_deg=PSI, view=view, cancel=tok
    )
    ev = next(gen)
    assert ev.stage == "fft"
    tok.cancel()
    with pytest.raises(Cancelled):
        for _ in gen:
            pass


def test_intensity_and_non_asm_configs(holo):
    f = FastEngine(holo, cfg(save_intensity=True), distance_m=Z)
    a = FastEngine(holo, cfg(), distance_m=Z)
    i = f.view_amplitude(h_angle_deg=5, v_angle_deg=0, aperture_deg=PSI, view="perspective")
    u = a.view_amplitude(h_angle_deg=5, v_angle_deg=0, aperture_deg=PSI, view="perspective")
    np.testing.assert_allclose(i, u**2, rtol=1e-5, atol=1e-6 * float(i.max()))
    # Fresnel configs go to the reference engine (same numbers)
    fr = cfg(method="fresnel", zero_pad=False)
    got = FastEngine(holo, fr, distance_m=Z).view_amplitude(aperture_deg=PSI, h_angle_deg=5)
    want = ReferenceEngine(holo, fr, distance_m=Z, float64_phase=True).view_amplitude(
        aperture_deg=PSI, h_angle_deg=5
    )
    np.testing.assert_allclose(got, want, rtol=1e-6)


def test_threaded_colours_equal_sequential(holo):
    eng = FastEngine(holo, cfg(), distance_m=Z)
    eng.threads = 1
    a = eng.view_amplitude(h_angle_deg=-7, v_angle_deg=3, aperture_deg=PSI, view="perspective")
    eng.threads = 3
    b = eng.view_amplitude(h_angle_deg=-7, v_angle_deg=3, aperture_deg=PSI, view="perspective")
    # the same numbers up to float32 rounding (FFT thread counts differ: 2 vs 1 per colour)
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6 * float(a.max()))


@pytest.mark.parametrize("apod", [True, False])
@pytest.mark.parametrize("view", ["orthographic", "perspective"])
def test_kept_work_arrays_do_not_leak_between_views(holo, view, apod):
    """The engine keeps spectra, column passes and scratch buffers between views: a view
    rendered after others (other angles, another φ, another ψ) equals the same view from a
    fresh engine (without apodisation the band edges carry full weight, so a stale bin
    would show)."""
    kw = dict(h_angle_deg=8.0, v_angle_deg=0.0, aperture_deg=PSI, view=view)
    fresh = FastEngine(holo, cfg(apod=apod), distance_m=Z).view_amplitude(**kw)
    eng = FastEngine(holo, cfg(apod=apod), distance_m=Z)
    first = eng.view_amplitude(**kw)
    for other in (
        {"h_angle_deg": -15.0},
        {"h_angle_deg": 19.0},
        {"h_angle_deg": 8.3},
        {"v_angle_deg": 3.0},
        {"aperture_deg": 4.0},
    ):
        o = eng.view_amplitude(**{**kw, **other})
        # a different picture (ψ also changes the output grid)
        assert o.shape != first.shape or np.abs(o - first).max() > 1e-3 * first.max()
    again = eng.view_amplitude(**kw)
    assert again.shape == fresh.shape
    np.testing.assert_allclose(first, fresh, rtol=1e-5, atol=1e-6 * float(fresh.max()))
    np.testing.assert_allclose(again, fresh, rtol=1e-5, atol=1e-6 * float(fresh.max()))


def test_perspective_strip_kept_once_per_colour_and_only_a_cache(holo):
    """Perspective views keep the y spectrum of the window rows per colour (one strip
    each: the one of another φ is dropped), filled column block by column block as views
    need them; it is only a cache: an engine that can keep nothing renders the same views,
    and so does a sweep whose columns were computed for other views."""
    kw = dict(h_angle_deg=-6.0, v_angle_deg=0.0, aperture_deg=PSI, view="perspective")
    eng = FastEngine(holo, cfg(), distance_m=Z)
    swept = [eng.view_amplitude(**{**kw, "h_angle_deg": th}) for th in (-19.0, 12.0, -6.0)]
    eng.view_amplitude(**{**kw, "v_angle_deg": 2.0})
    strips = [k for k in eng.cache.keys() if k[0] == "strip"]
    assert sorted(k[1] for k in strips) == [0, 1, 2]
    rows = {w.first_row for w in (eng.window(**{**kw, "v_angle_deg": p}) for p in (0.0, 2.0))}
    assert len(rows) == 2  # φ = 2° moves the window rows, and only its strips are left
    assert {k[2] for k in strips} == {eng.window(**{**kw, "v_angle_deg": 2.0}).first_row}
    bare = FastEngine(holo, cfg(), distance_m=Z, cache_bytes=0)
    for th, got in zip((-19.0, 12.0, -6.0), swept, strict=True):
        want = bare.view_amplitude(**{**kw, "h_angle_deg": th})
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6 * float(want.max()))
