"""The strip-and-thread SSIM and VIFp equal the implementation they replaced (kept in
reference_metrics.py) to 1e-12; uSSIM and the Hamming distance against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hol2lfd_qt.ctc import metrics as M
from hol2lfd_qt.errors import ParameterError

from .reference_metrics import ssim_reference, vifp_reference


def _images():
    rng = np.random.default_rng(11)
    y, x = np.mgrid[0:300, 0:257]
    tex = 30000 + 15000 * np.sin(x / 9.0) * np.cos(y / 4.0) + rng.normal(0, 3000, x.shape)
    tex = np.clip(np.rint(tex), 0, 65535).astype(np.uint16)
    noisy = np.clip(tex + rng.normal(0, 2500, tex.shape), 0, 65535).astype(np.uint16)
    sat = tex.copy()
    sat[40:140, 30:200] = 65535  # flat, saturated patches as clipped CTC views have
    sat[200:, :60] = 0
    return {
        "noise": (tex, noisy),
        "saturated": (tex, np.clip(sat.astype(float) * 0.97 + 800, 0, 65535)),
        "flat-test": (tex, np.full(tex.shape, 1234.0)),
        "small": (tex[:45, :50], noisy[:45, :50]),
    }


@pytest.mark.parametrize("case", ["noise", "saturated", "flat-test", "small"])
@pytest.mark.parametrize("workers", [1, 3])
def test_ssim_and_vifp_equal_the_former_implementation(case, workers):
    a, b = _images()[case]
    assert M.ssim(a, b, workers=workers) == pytest.approx(ssim_reference(a, b), abs=1e-12)
    assert M.vifp(a, b, workers=workers) == pytest.approx(vifp_reference(a, b), abs=1e-12)


def test_the_rendered_ctc_views_rate_as_before(tiny, holo128):
    from hol2lfd_qt.ctc.render import render_views
    from hol2lfd_qt.progress import drive

    ctc, _toml, _npy = tiny
    views = ctc.objective_views()[:3]
    ref = drive(render_views(holo128, ctc.config, views))
    noisy = holo128.field + 0.05 * np.abs(holo128.field).mean() * (1 + 1j)
    from hol2lfd_qt.hologram import Hologram

    dec = Hologram(field=noisy.astype(np.complex64), pitch=holo128.pitch,
                   wavelengths=holo128.wavelengths, name="n")  # fmt: skip
    got = drive(render_views(dec, ctc.config, views, clip=ref.clip))
    for r, g in zip(ref.views, got.views, strict=True):
        for c in range(3):
            a, b = r.image[:, :, c], g.image[:, :, c]
            assert M.ssim(a, b) == pytest.approx(ssim_reference(a, b), abs=1e-12)
            assert M.vifp(a, b) == pytest.approx(vifp_reference(a, b), abs=1e-12)


def test_hologram_plane_ssim_is_unchanged_at_data_range_one():
    rng = np.random.default_rng(4)
    x = rng.normal(size=(70, 66)) * 0.01
    y = x + rng.normal(size=x.shape) * 0.002
    assert M.ssim(x, y, data_range=1.0) == pytest.approx(
        ssim_reference(x, y, data_range=1.0), abs=1e-12
    )


def _ussim_by_hand(x, y):
    m = np.max(np.abs(x))
    out = 0.0
    for part in (np.real, np.imag):
        r = part(x) / m / 2 + 0.5
        t = np.clip(part(y) / m, -1, 1) / 2 + 0.5
        out += ssim_reference(t, r, data_range=1.0) / 2
    return out


def test_ussim_closed_forms():
    rng = np.random.default_rng(8)
    x = rng.normal(size=(60, 64, 2)) + 1j * rng.normal(size=(60, 64, 2))
    y = x + 0.1 * (rng.normal(size=x.shape) + 1j * rng.normal(size=x.shape))
    assert M.ussim_hologram(x, x) == pytest.approx([1.0, 1.0], abs=1e-12)
    got = M.ussim_hologram(x, y)
    assert got[1] == pytest.approx(_ussim_by_hand(x[..., 1], y[..., 1]), abs=1e-12)
    # the normalisation by max|ref| makes it blind to a common scale
    assert M.ussim_hologram(1e-3 * x, 1e-3 * y) == pytest.approx(got, abs=1e-12)
    # the decoded part is clipped to [-m, m]: a copy scaled far up reads as its sign
    m = np.max(np.abs(x[..., 0]))
    sign = np.sign(x[..., 0].real) * m + 1j * np.sign(x[..., 0].imag) * m
    assert M.ussim_hologram(x[..., :1], 1e6 * x[..., :1]) == pytest.approx(
        M.ussim_hologram(x[..., :1], sign[..., None]), abs=1e-12
    )
    assert math.isnan(M.ussim_hologram(np.zeros((50, 50)), x[:50, :50, 0])[0])


def test_hamming_distance_of_binary_holograms():
    rng = np.random.default_rng(9)
    a = rng.integers(0, 2, size=(40, 30, 3)).astype(bool)
    b = a.copy()
    b[:4, :5, 0] ^= True
    b[7, 7, 2] ^= True
    assert M.hamming_hologram(a, b) == [20, 0, 1]
    assert M.hamming_hologram(a.astype(np.float32), b.astype(np.float32)) == [20, 0, 1]
    pm = np.where(a, 1.0, -1.0)  # ±1 data: the samples that differ
    assert M.hamming_hologram(pm, np.where(b, 1.0, -1.0)) == [20, 0, 1]
    assert M.is_binary(pm) and not M.is_binary(pm + np.arange(30)[None, :, None])
    with pytest.raises(ParameterError, match="not binary"):
        M.hamming_hologram(pm, pm * np.arange(30)[None, :, None])


def test_the_transposed_strip_filters_give_the_former_filters_numbers_exactly():
    """Same 1-D filters in the same order on contiguous lines: bit for bit the former
    whole-image "valid" filter, also down-sampled, for odd sizes."""
    from . import reference_metrics as R

    rng = np.random.default_rng(12)
    img = rng.normal(30000, 9000, size=(301, 263))
    for n in (17, 9, 5, 3):
        g = R._gauss1d(n)
        assert np.array_equal(M._filter_valid(img, g), R._filter_valid(img, g))
        assert np.array_equal(M._downsample(img, g, 2), R._filter_valid(img, g)[::2, ::2])
