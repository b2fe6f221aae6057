"""Fitting a large colour view one channel per thread gives the tile the single-threaded
path gives, to the bit (every dtype, tone map and fit)."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.quilt import QuiltLayout
from hol2lfd_qt.quilt.assemble import (
    PARALLEL_PIXELS,
    ToneMap,
    _fit_tile,
    _fit_tile_serial,
    assemble,
    fit_tile,
    place_tiles,
)

LAYOUT = QuiltLayout(4, 3, 4 * 90, 3 * 120, quilt_aspect=0.75)


def views(kind, rng, n=1, shape=(520, 610, 3)):
    if kind == "float":
        return [rng.random(shape, dtype=np.float32) for _ in range(n)]
    if kind == "u8":
        return [rng.integers(0, 256, shape, dtype=np.uint8) for _ in range(n)]
    return [rng.integers(100, 60000, shape, dtype=np.uint16) for _ in range(n)]


@pytest.mark.parametrize("kind", ["float", "u8", "u16"])
@pytest.mark.parametrize("fit", ["letterbox", "crop"])
@pytest.mark.parametrize("gamma", [1.0, 2.2])
def test_threaded_tiles_equal_the_serial_ones(kind, fit, gamma):
    rng = np.random.default_rng(7)
    (view,) = views(kind, rng)
    assert view.shape[0] * view.shape[1] >= PARALLEL_PIXELS  # the threaded path is taken
    low, high = {"float": (0.0, 1.0), "u8": (0.0, 255.0), "u16": (100.0, 60000.0)}[kind]
    tone = ToneMap(low, high, gamma)
    threaded = _fit_tile(view, LAYOUT, fit, tone)
    serial = _fit_tile_serial(view, LAYOUT, fit, tone)
    assert threaded.dtype == np.float32 and threaded.shape == serial.shape
    assert np.array_equal(threaded, serial)
    assert threaded.std() > 0.01  # a real picture, not a black tile


def test_the_quilt_from_threaded_tiles_is_the_assembled_one():
    rng = np.random.default_rng(8)
    vs = views("u8", rng, n=LAYOUT.n_views, shape=(512, 520, 3))
    tiles = [fit_tile(v, LAYOUT, index=i) for i, v in enumerate(vs)]
    quilt = place_tiles(tiles, LAYOUT)
    serial = [_fit_tile_serial(v, LAYOUT, "letterbox", ToneMap(0.0, 255.0)) for v in vs]
    assert np.array_equal(quilt, place_tiles(serial, LAYOUT))
    assert np.array_equal(quilt, assemble(vs, LAYOUT))
