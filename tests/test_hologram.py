"""The Hologram data model and the memory estimate."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt import Hologram
from hol2lfd_qt.hologram import memory_needed


def test_hologram_normalises_and_validates():
    h = Hologram(np.ones((4, 6)), 1e-6, (5e-7,), name="x")
    assert h.field.dtype == np.complex64 and h.field.shape == (4, 6, 1)
    assert h.pitch == (1e-6, 1e-6) and h.shape == (4, 6) and h.size_m == (6e-6, 4e-6)
    with pytest.raises(ValueError, match="wavelength"):
        Hologram(np.ones((4, 6, 3)), 1e-6, (5e-7,))
    with pytest.raises(ValueError, match="metres"):
        Hologram(np.ones((4, 6)), 1e-6, (532,))
    with pytest.raises(ValueError, match="pitch"):
        Hologram(np.ones((4, 6)), -1e-6, (5e-7,))


def test_memory_estimate_scales_and_caps_the_sweep_images():
    small = memory_needed((1024, 1024), 3)
    big = memory_needed((2048, 2048), 3)
    assert big["field"] == 4 * small["field"] == 4 * 1024 * 1024 * 3 * 8
    assert big["reconstruct"] == 4 * small["reconstruct"]
    assert small["load_peak"] == pytest.approx(1.5 * small["field"])
    few = memory_needed((1024, 1024), 3, n_views=2)
    assert few["sweep"] - few["reconstruct"] == 2 * 1024 * 1024 * 3 * 4
    huge = memory_needed((4096, 4096), 3, n_views=48, spill_bytes=1 << 30)
    assert huge["sweep"] - huge["reconstruct"] == 1 << 30
    assert memory_needed((1024, 1024), 3, zero_pad=False)["reconstruct"] < small["reconstruct"]
