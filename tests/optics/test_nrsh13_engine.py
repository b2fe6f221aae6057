"""The NRSH 13 steps in the reference engine (docs/nrsh_port.md part 2 §1 order): each view equals
the steps composed by hand from the kernels in float64, and its 16-bit image is within
2 LSB of that composition for ≥ 99 % of the pixels (the BCOM parity tolerance)."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines.reference import ReferenceEngine
from hol2lfd_qt.optics.engines.reference_nrsh13 import steps_for
from hol2lfd_qt.optics.kernels import binary, dc_filter, emergimg, lowres, wut
from hol2lfd_qt.optics.kernels import fresnel as fres
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.nrsh13 import RunOptions, resolve_steps
from hol2lfd_qt.optics.kernels.postprocess import quantise

WLEN = (632.8e-9, 532e-9, 460e-9)


def _holo(shape, nch=3, seed=0, wlen=WLEN, pitch=3.45e-6):
    rng = np.random.default_rng(seed)
    f = (rng.standard_normal((*shape, nch)) + 1j * rng.standard_normal((*shape, nch))).astype(
        np.complex64
    )
    return Hologram(f, (pitch, pitch), tuple(wlen[:nch]))


def _within_2_lsb(a, b):
    qa = quantise(np.asarray(a, np.float32), 16).astype(np.int64)
    qb = quantise(np.asarray(b, np.float32), 16).astype(np.int64)
    return np.mean(np.abs(qa - qb) <= 2)


def _view(engine, **kw):
    return engine.view_image(**kw).image


def test_wut_view_is_dc_filter_alignment_and_twin_filter():
    h = _holo((32, 40))
    extra = {
        "dc_filter_type": "wut",
        "dc_filter_size": (0.3,),
        "img_flt": "L",
        "shift_yx_r": (-6.6035018e-4, 77.407184e-6),
        "shift_yx_g": (-3.1845007e-3, 6.1635088e-4),
    }
    cfg = NRSHConfig(
        wlen=WLEN,
        pixel_pitch=(3.45e-6,),
        method="fourier-fresnel",
        ref_wave_rad=1.06,
        extra=extra,
    )
    steps = steps_for(h, cfg, RunOptions(dataset="wut_disp"))
    eng = ReferenceEngine(h, cfg, distance_m=0.5, steps=steps)
    got = _view(eng)
    amp = []
    for c in range(3):
        u = fres.fourier_fresnel(
            h.channel(c), pitch=h.pitch, wavelength_m=WLEN[c], distance_m=0.5, ref_wave_rad=1.06
        )
        amp.append(np.abs(dc_filter.apply_dc_filter(u.astype(np.complex128), "wut", 0.3)))
    a = np.stack(amp, axis=2)
    # NRSH keeps each colour on its own Fresnel grid: the alignment rescales red and green
    a = wut.colour_align(
        a,
        wlen=WLEN,
        ref_wave_rad=1.06,
        pixel_pitch=3.45e-6,
        shift_yx_r=extra["shift_yx_r"],
        shift_yx_g=extra["shift_yx_g"],
    )
    a = wut.twin_filter(a, "L")
    assert got.shape == (32, 20, 3)
    np.testing.assert_allclose(got, a, rtol=0, atol=2e-5 * a.max())
    assert _within_2_lsb(got, a) >= 0.99


def test_wut_tag_is_what_switches_the_filters():
    h = _holo((16, 16), nch=1)
    cfg = NRSHConfig(
        wlen=WLEN[:1],
        pixel_pitch=(3.45e-6,),
        method="fourier-fresnel",
        ref_wave_rad=0.35,
        extra={"dc_filter_type": "wut", "dc_filter_size": (0.5,), "img_flt": "R"},
    )
    plain = _view(ReferenceEngine(h, cfg, distance_m=0.2))
    assert plain.shape == (16, 16, 1)
    wutv = _view(
        ReferenceEngine(h, cfg, distance_m=0.2, steps=steps_for(h, cfg, RunOptions("wut_disp")))
    )
    assert wutv.shape == (16, 8, 1)
    assert wutv[8, 7, 0] == 0 or wutv[8, 7, 0] < plain[8, 7, 0]  # the notch at the centre


def test_binary_hologram_is_prefiltered_once():
    rng = np.random.default_rng(3)
    bits = rng.random((32, 24, 1)) > 0.5
    h = Hologram(bits.astype(np.complex64), (1e-6, 1e-6), (532e-9,))
    cfg = NRSHConfig(
        wlen=(532e-9,), pixel_pitch=(1e-6,), method="asm", extra={"offaxisfilter": "h"}
    )
    # a boolean hologram (its kind comes from the file reader)
    steps = resolve_steps(cfg, RunOptions(dataset="bcom32_bin"), binary=True)
    eng = ReferenceEngine(h, cfg, distance_m=1e-4, steps=steps)
    assert eng.hologram.shape == (16, 24)
    f = binary.prefilter(bits[:, :, 0], offaxisfilter="h")
    u = prop.asm(f, pitch=(1e-6, 1e-6), wavelength_m=532e-9, distance_m=1e-4)
    np.testing.assert_allclose(_view(eng)[:, :, 0], np.abs(u), rtol=0, atol=1e-5 * np.abs(u).max())
    with pytest.raises(ParameterError, match="multiple of 4"):
        ReferenceEngine(
            Hologram(np.ones((30, 24), np.complex64), (1e-6, 1e-6), (532e-9,)),
            cfg,
            distance_m=1e-4,
            steps=steps,
        )


def test_emergimg_fresnel_in_the_engine():
    h = _holo((32, 32), nch=1, wlen=(632.8e-9,), pitch=2.2e-6)
    cfg = NRSHConfig(wlen=(632.8e-9,), pixel_pitch=(2.2e-6,), method="fresnel")
    eng = ReferenceEngine(h, cfg, distance_m=0.05, steps=steps_for(h, cfg, RunOptions("emergimg")))
    u = emergimg.emergimg_fresnel(
        h.channel(0), pixel_pitch=2.2e-6, wavelength_m=632.8e-9, distance_m=0.05
    )
    got = _view(eng)[:, :, 0]
    np.testing.assert_allclose(got, np.abs(u), rtol=0, atol=1e-5 * np.abs(u).max())
    plain = _view(ReferenceEngine(h, cfg, distance_m=0.05))[:, :, 0]
    # the same picture as the port's Fresnel, scaled by 1/(λz)
    np.testing.assert_allclose(got, plain / (632.8e-9 * 0.05), rtol=2e-4, atol=1e-3 * got.max())


def test_dr_aperture_mode_resizes_each_view():
    h = _holo((256, 256), nch=1, wlen=(532e-9,), pitch=1e-6)
    cfg = NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,), method="asm", save_intensity=True)
    steps = steps_for(h, cfg, RunOptions(resize_fun="DR"))
    eng = ReferenceEngine(h, cfg, distance_m=1e-3, steps=steps)
    v = eng.view_image(aperture_deg=(128, 128))
    assert v.image.shape == (62, 62, 1)
    assert v.pitch_m[0] == pytest.approx(1e-6 * 256 / 62)
    base = ReferenceEngine(h, cfg, distance_m=1e-3).view_image(aperture_deg=(128, 128)).image
    rho = lowres.aperture_ratio(
        wlen=(532e-9,), distance_m=1e-3, pixel_pitch=(1e-6,), aperture_px=(128, 128)
    )
    expect = lowres.fourier_resize(np.sqrt(base), rho) ** 2  # 3c squares after the resize
    np.testing.assert_allclose(v.image, expect, rtol=1e-4, atol=1e-6 * expect.max())
    with pytest.raises(ParameterError, match="pixel aperture"):
        eng.view_image(aperture_deg=0.0)


def test_targetres_mode_resizes_to_the_target():
    h = _holo((256, 256), nch=1, wlen=(532e-9,), pitch=1e-6)
    cfg = NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,), method="asm")
    ap, ratio = lowres.targetres_setup(
        shape=(256, 256), wlen=(532e-9,), pixel_pitch=1e-6, targetres=(128, 128), distances=[1e-3]
    )
    steps = steps_for(h, cfg, RunOptions(resize_fun="DR", targetres=(128, 128)))
    eng = ReferenceEngine(h, cfg, distance_m=1e-3, steps=steps, resize_ratio=ratio)
    assert eng.view_image(aperture_deg=ap).image.shape == (128, 128, 1)


def test_colour_alignment_with_two_pitches_is_refused_before_work():
    h = _holo((16, 16))
    cfg = NRSHConfig(
        wlen=WLEN, pixel_pitch=(3.45e-6, 3.5e-6), method="fourier-fresnel", ref_wave_rad=1.0
    )
    with pytest.raises(ParameterError, match="one pixel pitch"):
        ReferenceEngine(h, cfg, distance_m=0.5, steps=steps_for(h, cfg, RunOptions("wut_disp")))


def test_on_axis_tag_converts_the_hologram():
    h = _holo((16, 20), nch=1)
    cfg = NRSHConfig(
        wlen=WLEN[:1], pixel_pitch=(3.45e-6,), method="fourier-fresnel", ref_wave_rad=0.35
    )
    steps = steps_for(h, cfg, RunOptions("wut_disp_on_axis"))
    eng = ReferenceEngine(h, cfg, distance_m=0.2, steps=steps)
    j = np.arange(20)
    np.testing.assert_allclose(
        eng.hologram.channel(0), h.channel(0) * np.exp(2j * np.pi * 5 * j / 20), atol=1e-5
    )


@pytest.mark.parametrize(
    "shape, nch, method, needle",
    [
        ((15, 16), 1, "asm", "even-sized"),  # the wut notch on an odd field
        ((16, 15), 3, "asm", "even-sized"),
    ],
)
def test_wut_odd_sizes_are_refused_before_work(shape, nch, method, needle):
    h = _holo(shape, nch=nch)
    cfg = NRSHConfig(wlen=WLEN[:nch], pixel_pitch=(3.45e-6,), method=method)
    with pytest.raises(ParameterError, match=needle):
        ReferenceEngine(h, cfg, distance_m=0.01, steps=steps_for(h, cfg, RunOptions("wut_disp")))


def test_wut_odd_sizes_pass_with_fourier_fresnel():
    h = _holo((15, 17), nch=3)
    cfg = NRSHConfig(wlen=WLEN, pixel_pitch=(3.45e-6,), method="fourier-fresnel",
                     ref_wave_rad=1.0)  # fmt: skip
    eng = ReferenceEngine(h, cfg, distance_m=0.5, steps=steps_for(h, cfg, RunOptions("wut_disp")))
    assert eng.view_image().image.shape == (14, 16, 3)


def test_colour_alignment_brings_the_colours_of_a_point_together():
    """A Fourier hologram of one off-axis point: each colour reconstructs it at
    N·x0·p/(λ_c·r) pixels from the centre (its own Fresnel grid); after NRSH's alignment
    red and green land where blue does (physics, not a restatement)."""
    n, p, r = 64, 10e-6, 0.5
    x0 = 12 * WLEN[2] * r / (n * p)  # 12 pixels on blue's grid
    x = (np.arange(n) - n / 2) * p
    f = np.stack([np.repeat(np.exp(2j * np.pi * x0 * x / (lam * r))[None, :], n, 0)
                  for lam in WLEN], axis=2).astype(np.complex64)  # fmt: skip
    h = Hologram(f, (p, p), WLEN)
    cfg = NRSHConfig(wlen=WLEN, pixel_pitch=(p,), method="fourier-fresnel", ref_wave_rad=r,
                     extra={"dc_filter_size": (0.0,)})  # fmt: skip
    own = [np.abs(fres.fourier_fresnel(h.channel(c), pitch=(p, p), wavelength_m=WLEN[c],
                                       distance_m=r, ref_wave_rad=r)) for c in range(3)]  # fmt: skip
    peaks_before = [int(np.argmax(a[n // 2])) - n // 2 for a in own]
    assert peaks_before == [9, 10, 12]  # 12·λ2/λ0 = 8.72, 12·λ2/λ1 = 10.38
    eng = ReferenceEngine(h, cfg, distance_m=r, steps=steps_for(h, cfg, RunOptions("wut_disp")))
    img = _view(eng)
    peaks = [int(np.argmax(img[n // 2, :, c])) - n // 2 for c in range(3)]
    assert all(abs(k - 12) <= 1 for k in peaks), peaks


def test_wut_dc_filter_removes_the_zero_order_and_keeps_the_image():
    """A Fourier hologram of a bias (the zero order, reconstructed at the centre) plus an
    off-axis point: the wut notch of size 0.3 zeroes the centre, the point stays."""
    n, p, r = 64, 10e-6, 0.5
    j = np.arange(n)
    f = (1 + np.exp(2j * np.pi * 20 * j / n))[None, :, None].repeat(n, 0).astype(np.complex64)
    h = Hologram(f, (p, p), WLEN[:1])
    cfg = NRSHConfig(wlen=WLEN[:1], pixel_pitch=(p,), method="fourier-fresnel", ref_wave_rad=r,
                     extra={"dc_filter_size": (0.3,)})  # fmt: skip
    plain = _view(ReferenceEngine(h, cfg, distance_m=r))[:, :, 0]
    img = _view(ReferenceEngine(h, cfg, distance_m=r,
                                steps=steps_for(h, cfg, RunOptions("wut_disp"))))[:, :, 0]  # fmt: skip
    assert plain[32, 32] == pytest.approx(n * n, rel=1e-5)  # the zero order
    assert img[32, 32] == 0
    assert img[32, 52] == pytest.approx(plain[32, 52], rel=1e-6) == pytest.approx(n * n, rel=1e-5)


def test_custom_resize_sees_the_amplitude_and_3c_squares_after_it():
    h = _holo((32, 32), nch=1, wlen=(532e-9,), pitch=1e-6)
    cfg = NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,), method="asm", save_intensity=True)
    seen = []

    def halve(a):
        seen.append(float(a.max()))
        return a[::2, ::2]

    opts = RunOptions(resize_fun=halve)
    eng = ReferenceEngine(h, cfg, distance_m=1e-4, steps=steps_for(h, cfg, opts), options=opts)
    v = eng.view_image()
    amp = np.abs(prop.asm(h.channel(0), pitch=(1e-6, 1e-6), wavelength_m=532e-9, distance_m=1e-4))
    assert seen[0] == pytest.approx(amp.max(), rel=1e-5)  # the amplitude, not |U|²
    np.testing.assert_allclose(v.image[:, :, 0], amp[::2, ::2] ** 2, rtol=1e-4)
    assert v.pitch_m == (2e-6, 2e-6)
