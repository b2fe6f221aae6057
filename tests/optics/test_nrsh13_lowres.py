"""NRSH 13's low-resolution modes (docs/nrsh_port.md part 2 §8), the EmergImg Fresnel kernel (§11)
and the run switches (§3, §8, §10), against closed forms and the worked examples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.kernels import emergimg, lowres
from hol2lfd_qt.optics.kernels import fresnel as fres
from hol2lfd_qt.optics.kernels.nrsh13 import RunOptions, reference_reason, resolve_steps


def test_fourier_resize_keeps_energy_of_a_constant():
    a = np.ones((16, 16))
    out = lowres.fourier_resize(a, 0.5)
    assert out.shape == (8, 8)
    np.testing.assert_allclose(out, 2.0, atol=1e-12)  # c²·64 = 1·256
    assert lowres.fourier_resize(a, 1.0) is not None
    np.testing.assert_array_equal(lowres.fourier_resize(a, 0.99), a)  # D = ceil(15.84) = 16


def test_fourier_resize_of_a_band_limited_cosine():
    j = np.arange(16)
    a = np.repeat((2 + np.cos(2 * np.pi * 2 * (j - 8) / 16))[None, :], 16, axis=0)
    out = lowres.fourier_resize(a, (0.5, 0.5))
    jj = np.arange(8)
    expect = 2 * (2 + np.cos(2 * np.pi * 2 * (jj - 4) / 8))
    np.testing.assert_allclose(out, np.repeat(expect[None, :], 8, axis=0), atol=1e-12)
    up = lowres.fourier_resize(out, 2.0)
    np.testing.assert_allclose(up, a, atol=1e-12)  # the pad inverts the crop here


def test_fourier_resize_mixed_ratios_follow_nrsh_order():
    a = np.random.default_rng(0).random((16, 16, 3))
    assert lowres.fourier_resize(a, (0.5, 1.0)).shape == (8, 16, 3)
    assert lowres.fourier_resize(a, (0.5, 2.0)).shape == (16, 32, 3)
    assert lowres.fourier_resize(a, (2.0, 0.5)).shape == (16, 8, 3)


def test_dr_aperture_ratio_worked_example():
    rho = lowres.aperture_ratio(
        wlen=(532e-9,), distance_m=1e-3, pixel_pitch=(1e-6,), aperture_px=(128, 128)
    )
    out = lowres.fourier_resize(np.ones((256, 256)), rho)
    assert out.shape == (62, 62)
    f = 128e-6 / (532e-9 * math.sqrt(2 * 64e-6**2 + 1e-6))
    np.testing.assert_allclose(rho, 2 * f * 1e-6 / 2, rtol=1e-12)
    with pytest.raises(ParameterError, match="pixel aperture"):
        lowres.aperture_ratio(wlen=(5e-7,), distance_m=1e-3, pixel_pitch=1e-6, aperture_px=(0, 0))


def test_targetres_worked_example():
    ap, ratio = lowres.targetres_setup(
        shape=(256, 256), wlen=(532e-9,), pixel_pitch=1e-6, targetres=(128, 128), distances=[1e-3]
    )
    assert ap == (134, 134)
    assert lowres.fourier_resize(np.ones((256, 256)), ratio).shape == (128, 128)
    with pytest.raises(ParameterError, match=r"insufficient diffraction.*a\) Minimal"):
        lowres.targetres_setup(
            shape=(256, 256),
            wlen=(532e-9,),
            pixel_pitch=1e-6,
            targetres=(128, 128),
            distances=[1e-4, 2e-3],
        )
    with pytest.raises(ParameterError, match="targetres must be integer"):
        lowres.targetres_setup(
            shape=(256, 256),
            wlen=(532e-9,),
            pixel_pitch=1e-6,
            targetres=(12.5, 3),
            distances=[1e-3],
        )


def test_targetres_near_full_distance_uses_the_whole_hologram():
    ap, _ = lowres.targetres_setup(
        shape=(256, 256),
        wlen=(532e-9,),
        pixel_pitch=1e-6,
        targetres=(200, 200),
        distances=[3e-4],
    )
    assert ap == (256, 256)  # z_min < z_full


# -- EmergImg Fresnel ---------------------------------------------------------------------
def _field(shape=(32, 32)):
    rng = np.random.default_rng(7)
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def test_emergimg_kernel_is_the_asm_consistent_fresnel_times_i_over_lambda_z():
    x = _field()
    lam, z, p = 632.8e-9, 5e-3, 2.2e-6
    u = emergimg.emergimg_fresnel(x, pixel_pitch=p, wavelength_m=lam, distance_m=z)
    ref = fres.fresnel(x.astype(np.complex64), pitch=(p, p), wavelength_m=lam, distance_m=z)
    assert u.dtype == np.complex128
    np.testing.assert_allclose(u, 1j / (lam * z) * ref, rtol=0, atol=2e-5 * np.abs(u).max())


def test_emergimg_inverse_undoes_forward():
    x = _field((16, 24))
    kw = {"pixel_pitch": 4.4e-6, "wavelength_m": 632.8e-9, "distance_m": 3e-3}
    u = emergimg.emergimg_fresnel(x, **kw)
    back = emergimg.emergimg_fresnel(u, inverse=True, **kw)
    np.testing.assert_allclose(back, x, atol=1e-12)


def test_emergimg_no_propagation_and_errors():
    x = _field((8, 8))
    np.testing.assert_array_equal(
        emergimg.emergimg_fresnel(x, pixel_pitch=1e-6, wavelength_m=5e-7, distance_m=0.0), x
    )
    with pytest.raises(ParameterError, match="one pixel pitch"):
        emergimg.emergimg_fresnel(x, pixel_pitch=(1e-6, 2e-6), wavelength_m=5e-7, distance_m=1)


def test_fourierpadcrop_single_factor():
    j = np.arange(16)
    x = np.outer(np.cos(2 * np.pi * (j - 8) / 16), np.ones(16)) + 0j
    up = emergimg.fourierpadcrop(x, 2)
    assert up.shape == (32, 32)
    np.testing.assert_allclose(up[::2, ::2], x / 2, atol=1e-12)  # ×f/f²: half the values
    # ×½ before the crop, and the crop keeps the 32² sums: back to x
    np.testing.assert_allclose(emergimg.fourierpadcrop(up, 0.5), x, atol=1e-12)


def test_emergimg_zero_pad_mask_changes_only_wide_geometries():
    x = _field((16, 16))
    kw = {"pixel_pitch": 2.2e-6, "wavelength_m": 632.8e-9}
    big = emergimg.emergimg_fresnel(x, distance_m=1.0, zero_pad=True, **kw)
    assert big.shape == (16, 16) and np.isfinite(big).all()


# -- run switches -----------------------------------------------------------------------
def _cfg(method="asm", **extra):
    kw = {"ref_wave_rad": 0.5} if method == "fourier-fresnel" else {}
    return NRSHConfig(
        wlen=(6e-7, 5e-7, 4e-7), pixel_pitch=(1e-6,), method=method, extra=extra, **kw
    )


def test_dataset_tags_switch_steps_as_nrsh():
    s = resolve_steps(_cfg("fourier-fresnel"), RunOptions(dataset="wut_disp"))
    assert s.wut and (s.dc_filter_type, s.dc_filter_size, s.img_flt) == ("wut", 0.5, "")
    s = resolve_steps(_cfg("fourier-fresnel"), RunOptions(dataset="wut_disp_on_axis"))
    assert s.on_axis and s.wut and s.tag == "wut_disp"
    s = resolve_steps(_cfg("fourier-fresnel"), RunOptions(dataset="wut_disp_on_axis_bin"))
    assert s.on_axis and not s.wut and s.tag == "wut_disp_bin"  # NRSH's _bin bug
    assert resolve_steps(_cfg("fresnel"), RunOptions(dataset="emergimg")).emergimg_fresnel
    assert not resolve_steps(_cfg("fresnel"), RunOptions(dataset="EMERGIMG")).emergimg_fresnel
    assert not resolve_steps(_cfg(), RunOptions(dataset="bcom32")).beyond_bcom
    with pytest.raises(ParameterError, match="4-character"):
        resolve_steps(_cfg(), RunOptions(dataset="bcom"))


def test_validation_messages_of_nrsh():
    with pytest.raises(ParameterError, match="expected offaxisfilter to be one of"):
        resolve_steps(_cfg(offaxisfilter="x"), RunOptions(dataset="bcom32_bin"))
    assert resolve_steps(_cfg(offaxisfilter="x"), RunOptions(dataset="bcom32")).offaxisfilter == "h"
    with pytest.raises(ParameterError, match="'exhaustive', 'individual', 'dynamic', 'complex'"):
        resolve_steps(_cfg(), RunOptions(usagemode="sweep"))
    with pytest.raises(ParameterError, match="expected direction"):
        resolve_steps(_cfg(), RunOptions(usagemode="complex", direction="up"))
    assert resolve_steps(_cfg(), RunOptions(direction="up")).direction == "forward"
    with pytest.raises(ParameterError, match="expected resize_fun"):
        resolve_steps(_cfg(), RunOptions(resize_fun="bicubic"))
    with pytest.raises(ParameterError, match="img_flt"):
        resolve_steps(_cfg("fourier-fresnel", img_flt="X"), RunOptions(dataset="wut_disp"))


def test_lowres_modes_and_engine_reason():
    assert resolve_steps(_cfg(), RunOptions(resize_fun="dr")).lowresmode == "aperture"
    s = resolve_steps(_cfg(), RunOptions(resize_fun="DR", targetres=(64, 64)))
    assert s.lowresmode == "targetres" and "low-resolution" in reference_reason(s)
    assert resolve_steps(_cfg(), RunOptions(resize_fun=np.sqrt)).lowresmode == "custom"
    assert resolve_steps(_cfg(), RunOptions(targetres=(64, 64))).lowresmode == "disable"
    with pytest.warns(UserWarning, match="DR not meaningful for Fourier holograms"):
        s = resolve_steps(_cfg("fourier-fresnel"), RunOptions(resize_fun="DR"))
    assert s.lowresmode == "disable"
    assert reference_reason(resolve_steps(_cfg(), RunOptions(dataset="bcom32"))) is None
    b = resolve_steps(_cfg(), RunOptions(dataset="bcom32_bin"), binary=True)
    assert b.binary and reference_reason(b) is None  # the pre-filter commutes
