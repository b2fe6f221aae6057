"""Small objects for the SHT tests (k·a of order 10-60 so every test runs in seconds)."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.sht import PointCloud


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def random_cloud(rng):
    """Factory: ``n`` points in a ball of radius ``a_m``, one of them on its surface."""

    def make(n: int, a_m: float) -> PointCloud:
        p = rng.normal(size=(n, 3))
        r = a_m * rng.uniform(0.2, 1.0, n) ** (1 / 3)
        r[0] = a_m
        p *= (r / np.linalg.norm(p, axis=1))[:, None]
        amp = rng.normal(size=n) + 1j * rng.normal(size=n)
        return PointCloud(p, amp, name="random cloud")

    return make
