"""Properties of the NRSH 13 kernels over random sizes and parameters (Hypothesis)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hol2lfd_qt.optics.kernels import binary, dc_filter, lowres, wut

sizes = st.integers(min_value=2, max_value=24)
ratios = st.floats(min_value=0.2, max_value=3.0, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(sizes, sizes, ratios, ratios)
def test_fourier_resize_shapes_follow_nrsh(r, c, rr, rc):
    a = np.random.default_rng(r * 31 + c).random((r, c))
    out = lowres.fourier_resize(a, (rr, rc))
    d = (math.ceil(r * rr), math.ceil(c * rc))
    if d == (r, c):
        expect = (r, c)
    elif (rr < 1 and rc < 1) or (rr > 1 and rc > 1):
        expect = d
    elif rc == 1:
        expect = (d[0], c)
    else:
        expect = (r, d[1])
    assert out.shape == expect
    assert np.isfinite(out).all() and (out >= 0).all()


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 16).map(lambda n: 2 * n), st.integers(1, 16).map(lambda n: 2 * n),
       st.floats(0, 1))  # fmt: skip
def test_wut_mask_is_point_symmetric_and_in_unit_range(r, c, q):
    m = dc_filter.wut_mask((r, c), q)
    assert m.shape == (r, c) and (m >= 0).all() and (m <= 1).all()
    np.testing.assert_array_equal(m, m[::-1, ::-1])


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6).map(lambda n: 4 * n), st.integers(1, 12), st.sampled_from("hv"),
       st.floats(0.1, 10))  # fmt: skip
def test_prefilter_norm_is_reffronorm(n, other, off, norm):
    shape = (n, other) if off == "h" else (other, n)
    x = np.random.default_rng(n + other).random(shape) > 0.3
    out = binary.prefilter(x, offaxisfilter=off, reffronorm=(norm,))
    if np.abs(out).max() > 0:
        assert math.isclose(float(np.linalg.norm(out)), norm, rel_tol=1e-5)


@settings(max_examples=60, deadline=None)
@given(sizes, sizes)
def test_on_axis_conversion_keeps_the_modulus(r, c):
    x = np.random.default_rng(r + 7 * c).standard_normal((r, c))
    np.testing.assert_allclose(np.abs(wut.on_axis_to_off_axis(x)), np.abs(x), atol=1e-12)
