"""Backends agree; coefficient layouts round-trip; the Euler convention is pinned."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.errors import SHTError
from hol2lfd_qt.sht import estimate as es
from hol2lfd_qt.sht import transform as tr


def _random_cilm(lmax, rng):
    c = rng.normal(size=(2, lmax + 1, lmax + 1)) + 1j * rng.normal(size=(2, lmax + 1, lmax + 1))
    mask = np.tril(np.ones((lmax + 1, lmax + 1), bool))
    c *= mask
    c[1, :, 0] = 0
    return c


def test_pair_layout_round_trip(rng):
    c = _random_cilm(17, rng)
    np.testing.assert_allclose(tr.pair_to_cilm(tr.cilm_to_pair(c), 17), c, atol=1e-15)


@pytest.mark.parametrize("backend", tr.BACKENDS)
def test_backends_give_the_same_numbers(backend, rng):
    lmax = 24
    c = _random_cilm(lmax, rng)
    ref = tr.synthesis(c, backend="pyshtools-fortran")
    g = tr.synthesis(c, backend=backend)
    assert np.abs(g - ref).max() < 1e-12 * np.abs(ref).max()
    np.testing.assert_allclose(tr.analysis(g, backend=backend), c, atol=1e-12)
    # point evaluation agrees with the grid values at grid nodes
    theta, phi = tr.glq_grid(lmax)
    vals = tr.evaluate(c, theta[[2, 7]], phi[[5, 30]], backend=backend)
    np.testing.assert_allclose(vals, ref[[2, 7], [5, 30]], rtol=1e-11)


def test_grid_is_the_sht_md_direction_convention(rng):
    # Y_1^0 ∝ cos θ: a field equal to z on the unit sphere has only (l, m) = (1, 0)
    theta, phi = tr.glq_grid(8)
    z = np.broadcast_to(np.cos(theta)[:, None], (theta.size, phi.size)).astype(complex)
    c = tr.analysis(z)
    c10 = c[0, 1, 0]
    assert abs(c10 - np.sqrt(4 * np.pi / 3)) < 1e-12
    c[0, 1, 0] = 0
    assert np.abs(c).max() < 1e-12


@pytest.mark.parametrize("backend", ["ducc0", "pyshtools"])
def test_rotation_convention_is_f_of_rt_a(backend, rng):
    lmax = 20
    c = _random_cilm(lmax, rng)
    al, be, ga = 0.4, 1.1, -0.7
    rot = tr.euler_matrix(al, be, ga)
    a = rng.normal(size=(6, 3))
    a /= np.linalg.norm(a, axis=1)[:, None]
    b = a @ rot  # rows: R^T a
    ref = tr.evaluate(c, np.arccos(b[:, 2]), np.arctan2(b[:, 1], b[:, 0]))
    cr = tr.rotate(c, al, be, ga, backend=backend)
    got = tr.evaluate(cr, np.arccos(a[:, 2]), np.arctan2(a[:, 1], a[:, 0]))
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


def test_euler_matrix_is_z_y_z():
    r = tr.euler_matrix(np.pi / 2, 0.0, 0.0)
    np.testing.assert_allclose(r @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-15)
    r = tr.euler_matrix(0.0, np.pi / 2, 0.0)
    np.testing.assert_allclose(r @ [0, 0, 1.0], [1.0, 0, 0], atol=1e-15)


def test_estimate_scales_and_refuses():
    e1, e2 = es.estimate(256), es.estimate(1024)
    # memory ∝ lmax² (x16 for x4 in lmax, beyond a fixed overhead), time ∝ ~lmax³
    grow = (e2.memory_bytes - es.estimate(0).memory_bytes) / (
        e1.memory_bytes - es.estimate(0).memory_bytes
    )
    assert 15 < grow < 17
    # the transforms' term ∝ lmax³ (the whole estimate adds fixed and first-run costs)
    assert dict(e2.terms)["sht"] > 30 * dict(e1.terms)["sht"]
    assert e2.seconds > e1.seconds
    with pytest.raises(SHTError, match="lmax: .*GiB allowed"):
        es.check_resources(es.estimate(100_000))
    with pytest.raises(SHTError, match="pyshtools at lmax 1024 needs about 8.0 GiB"):
        tr.rotate(
            np.zeros((2, 1025, 1025), complex),
            0,
            0,
            0,
            backend="pyshtools",
            memory_limit_bytes=2**30,
        )
