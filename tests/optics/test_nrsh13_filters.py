"""NRSH 13's DC filter (docs/nrsh_port.md part 2 §4), binary pre-filter (§5) and WUT steps (§6, §7),
against closed forms, hand-worked cases and independent restatements."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import windows as sw

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.kernels import binary, dc_filter, wut


# -- DC filter -------------------------------------------------------------------------
def test_wut_notch_by_hand():
    m = dc_filter.wut_mask((20, 20), 0.5)  # fx = fy = 10, wx = wy = mround(3.5) = 4
    ramp = np.array([0.25, 0.5, 0.75, 1, 1, 1, 1, 0.75, 0.5, 0.25])
    expect = np.ones((20, 20))
    expect[5:15, 5:15] = 1 - np.outer(ramp, ramp)
    np.testing.assert_array_equal(m, expect)
    assert m[10, 10] == 0 and m[5, 5] == 1 - 1 / 16 and m[5, 10] == 0.75 and m[4, 10] == 1


def test_wut_notch_rectangular_and_empty():
    m = dc_filter.wut_mask((8, 40), 0.15)  # fx = 2·mround(3) = 6, fy = 2·mround(0.6) = 2
    assert (m[3:5, 17:23] < 1).all() and (m[:3] == 1).all() and (m[:, :17] == 1).all()
    np.testing.assert_array_equal(dc_filter.wut_mask((9, 9), 0.0), np.ones((9, 9)))


def test_dc_filter_size_rules():
    with pytest.warns(UserWarning, match="The default value of 0.50 is used"):
        m = dc_filter.dc_mask((16, 16), "wut", 1.5)
    np.testing.assert_array_equal(m, dc_filter.wut_mask((16, 16), 0.5))
    with pytest.raises(ParameterError, match="non-negative"):
        dc_filter.dc_mask((16, 16), "wut", -0.1)
    with pytest.raises(ParameterError, match="even-sized"):
        dc_filter.dc_mask((15, 16), "WUT", 0.5)


@pytest.mark.parametrize(
    "name, ref",
    [
        ("hann", lambda n: sw.hann(n, sym=True)),
        ("hanning", lambda n: sw.hann(n, sym=True)),
        ("hamming", lambda n: sw.hamming(n, sym=True)),
        ("blackman", lambda n: sw.blackman(n, sym=True)),
        ("bartlett", lambda n: sw.bartlett(n, sym=True)),
        ("triang", lambda n: sw.triang(n, sym=True)),
        ("gausswin", lambda n: sw.gaussian(n, (n - 1) / 5, sym=True)),
        ("tukeywin", lambda n: sw.tukey(n, 0.5, sym=True)),
        ("kaiser", lambda n: sw.kaiser(n, 0.5, sym=True)),
        ("rectwin", lambda n: sw.boxcar(n)),
    ],
)
@pytest.mark.parametrize("n", [1, 2, 7, 8])
def test_windows_against_scipy(name, ref, n):
    np.testing.assert_allclose(dc_filter.window(name, n), ref(n), rtol=1e-12, atol=1e-14)


def test_window_filter_by_hand():
    m = dc_filter.dc_mask((16, 20), "Hann", 0.5)  # fr = 8, fc = 10, pads 4 and 5
    w8 = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(8) / 7)
    w10 = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(10) / 9)
    expect = np.ones((16, 20))
    expect[4:12, 5:15] = 1 - np.outer(w8, w10)
    np.testing.assert_allclose(m, expect, atol=1e-15)
    zero = dc_filter.dc_mask((16, 16), "rectwin", 0.5)
    assert (zero[4:12, 4:12] == 0).all() and zero[3, 8] == 1
    np.testing.assert_array_equal(dc_filter.dc_mask((16, 16), "hann", 0.0), np.ones((16, 16)))


def test_window_filter_errors():
    with pytest.raises(ParameterError, match="nonconformant"):
        dc_filter.dc_mask((15, 16), "hann", 0.5)
    with pytest.raises(ParameterError, match="feval: function 'nope' not found"):
        dc_filter.dc_mask((16, 16), "nope", 0.5)


def test_dc_filter_multiplies_every_channel_alike():
    rng = np.random.default_rng(1)
    u = (rng.standard_normal((12, 12, 3)) + 1j * rng.standard_normal((12, 12, 3))).astype(
        np.complex64
    )
    out = dc_filter.apply_dc_filter(u, "wut", 0.5)
    m = dc_filter.wut_mask((12, 12), 0.5)
    assert out.dtype == np.complex64
    for c in range(3):
        np.testing.assert_allclose(out[:, :, c], u[:, :, c] * m, rtol=1e-6)


# -- binary pre-filter -------------------------------------------------------------------
def test_carrier_is_a_quarter_band_ramp():
    n = 16
    k = np.arange(n)
    np.testing.assert_allclose(
        binary.carrier(n), np.exp(1j * np.pi / 2 * (k - n / 2 + 0.5)), atol=2e-6
    )


def _literal(x, axis):
    """The steps of §5 in float64 with explicit DFT matrices (no FFT library)."""
    n = x.shape[axis]
    k = np.arange(n)
    m = np.exp(1j * 2 * np.pi * ((k - n / 2) + 0.5) / n * n / 4)
    y = x * (m[None, :] if axis else m[:, None])

    def dft(a, inv=False):
        r, c = a.shape
        fr = np.exp((2j if inv else -2j) * np.pi * np.outer(np.arange(r), np.arange(r)) / r)
        fc = np.exp((2j if inv else -2j) * np.pi * np.outer(np.arange(c), np.arange(c)) / c)
        out = fr @ a @ fc.T
        return out / (r * c) if inv else out

    s = np.fft.ifftshift(dft(np.fft.fftshift(y)))
    s = s[:, n // 4 : 3 * n // 4] if axis else s[n // 4 : 3 * n // 4]
    out = np.fft.ifftshift(dft(np.fft.fftshift(s), inv=True))
    return out / np.linalg.norm(out)


@pytest.mark.parametrize("off, axis, shape", [("h", 0, (8, 12)), ("V", 1, (6, 16))])
def test_prefilter_against_the_literal_steps(off, axis, shape):
    x = np.random.default_rng(2).random(shape) > 0.5
    out = binary.prefilter(x, offaxisfilter=off)
    assert out.dtype == np.complex64
    half = list(shape)
    half[axis] //= 2
    assert out.shape == tuple(half)
    np.testing.assert_allclose(out, _literal(x.astype(float), axis), atol=3e-6)


def test_prefilter_keeps_one_sideband_of_a_fringe():
    n, f = 32, 4  # X = 1 + cos(2π f k/N): the carrier moves DC and +f out, −f stays inside
    k = np.arange(n)
    x = np.repeat((1 + np.cos(2 * np.pi * f * k / n))[:, None], 8, axis=1)
    out = binary.prefilter(x, offaxisfilter="h", reffronorm=(2.0,))
    np.testing.assert_allclose(np.abs(out), 2.0 / np.sqrt(out.size), rtol=1e-5)


def test_prefilter_norm_per_channel_and_sizes():
    x = np.random.default_rng(3).random((8, 8, 3)) > 0.5
    out = binary.prefilter(x, reffronorm=(1.0, 2.0, 3.0))
    assert out.shape == (4, 8, 3)
    np.testing.assert_allclose(
        [np.linalg.norm(out[:, :, c]) for c in range(3)], [1, 2, 3], rtol=1e-5
    )
    with pytest.raises(ParameterError, match="multiple of 4"):
        binary.prefilter(np.zeros((10, 8), bool))
    with pytest.raises(ParameterError, match="multiple of 4 columns"):
        binary.prefilter(np.zeros((8, 10), bool), offaxisfilter="v")


# -- WUT ---------------------------------------------------------------------------------
@pytest.mark.parametrize("shape, s", [((6, 8), 2), ((5, 7), 2), ((4, 250), 63)])
def test_on_axis_conversion_is_a_carrier(shape, s):
    x = np.random.default_rng(4).random(shape)
    assert wut.on_axis_shift(shape[1]) == s
    j = np.arange(shape[1])
    np.testing.assert_allclose(
        wut.on_axis_to_off_axis(x), x * np.exp(2j * np.pi * s * j / shape[1])[None, :], atol=1e-12
    )


def _align(a, wlen, shift_r=(0, 0), shift_g=(0, 0), pitch=1e-5):
    return wut.colour_align(
        a, wlen=wlen, ref_wave_rad=1.0, pixel_pitch=pitch, shift_yx_r=shift_r, shift_yx_g=shift_g
    )


def test_alignment_with_equal_wavelengths_only_shifts():
    a = np.random.default_rng(5).random((16, 20, 3))
    lam = 5e-7
    # s = ((shift·[R, C])/λ)/r·p = (2.5, 1.5) px: content moves by ceil(s) = (3, 2)
    shift = (2.5 * lam / (16 * 1e-5), 1.5 * lam / (20 * 1e-5))
    out = _align(a, (lam, lam, lam), shift_r=shift)
    np.testing.assert_allclose(out[3:, 2:, 0], a[:-3, :-2, 0], atol=1e-12)
    assert (out[:3, :, 0] == 0).all()
    np.testing.assert_allclose(out[:, :, 1:], a[:, :, 1:], atol=1e-12)


def test_alignment_magnifies_without_compensation():
    a = np.ones((8, 8, 3))
    out = _align(a, (1e-6, 5e-7, 5e-7))  # N_R = 2·[8, 8]: red shrinks by 64/256
    np.testing.assert_allclose(out[:, :, 0], 0.25, atol=1e-12)
    np.testing.assert_allclose(out[:, :, 1:], 1.0, atol=1e-12)
    mono = np.ones((8, 8))
    assert _align(mono, (1e-6,)) is not None and (_align(mono, (1e-6,)) == 1).all()


def test_alignment_errors():
    with pytest.raises(ParameterError, match="nonconformant"):
        _align(np.ones((8, 8, 3)), (6e-7, 5e-7, 4e-7), pitch=(1e-5, 2e-5))
    with pytest.raises(ParameterError, match="PADSIZE"):
        _align(np.ones((7, 8, 3)), (6e-7, 5e-7, 4e-7))


def test_twin_filter_halves():
    a = np.arange(7 * 2).reshape(2, 7)
    np.testing.assert_array_equal(wut.twin_filter(a, "r"), a[:, :4])
    np.testing.assert_array_equal(wut.twin_filter(a, "L"), a[:, 4:])
    assert wut.twin_filter(a, "") is a
    with pytest.raises(ParameterError, match="expected img_flt to be R or L"):
        wut.twin_filter(a, "x")


def test_prefilter_recovers_the_object_wave_of_an_off_axis_hologram():
    """H = |R + O|² with a reference R = exp(iπk/2) (a quarter-band tilt along the rows):
    the pre-filter keeps R*·O's sideband, so its output is the object wave O on every other
    row (normalised), its phase ramp along the columns included."""
    n = 64
    k = np.arange(n)[:, None]
    j = np.arange(32)[None, :]
    obj = 0.05 * np.exp(-((k - 32) ** 2) / (2 * 10**2)) * np.exp(2j * np.pi * 3 * j / 32)
    holo = np.abs(np.exp(1j * np.pi / 2 * k) + obj) ** 2
    out = binary.prefilter(holo, offaxisfilter="h")
    expect = np.abs(obj[::2]) / np.linalg.norm(obj[::2])
    assert np.abs(np.abs(out) - expect).max() < 0.03 * expect.max()
    ramp = np.angle(out[16, 1:] / out[16, :-1])
    assert abs(ramp.mean() - 2 * np.pi * 3 / 32) < 2e-3
    assert np.abs(ramp - 2 * np.pi * 3 / 32).max() < 0.05
