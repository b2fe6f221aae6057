"""The sampling is the hologram's (issue 21 item 4): NRSH 13's steps (targetres and DR
resizing, the complex field, WUT colour alignment) read pitch and wavelengths from the
Hologram, so a config whose sampling lines disagree changes nothing of the result."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.app import nrsh13
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig

P, LAM = 1e-6, 532e-9


def _holo():
    rng = np.random.default_rng(4)
    f = (rng.standard_normal((128, 128, 1)) + 1j * rng.standard_normal((128, 128, 1))).astype(
        np.complex64
    )
    return Hologram(f, (P, P), (LAM,), name="rnd")


@pytest.mark.parametrize(
    "options, aperture",
    [
        (nrsh13.RunOptions(resize_fun="DR", targetres=(32, 32)), (128, 128)),
        (nrsh13.RunOptions(resize_fun="DR"), (64, 64)),
    ],
    ids=["targetres", "dr-aperture"],
)
def test_a_stale_config_sampling_changes_nothing(options, aperture):
    holo = _holo()
    same = NRSHConfig(wlen=(LAM,), pixel_pitch=(P,), bit_depth=16)
    stale = NRSHConfig(wlen=(640e-9,), pixel_pitch=(2 * P,), bit_depth=16)
    kw = {"distance_m": 1e-3, "aperture": aperture, "options": options}
    a, name_a = nrsh13.render_one(holo, same, **kw)
    b, name_b = nrsh13.render_one(holo, stale, **kw)
    assert a.shape == b.shape and np.array_equal(a, b)
    assert a.shape[:2] != holo.shape  # the resize ran
