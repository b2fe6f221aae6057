"""The sweep's PNG path: blockwise quantisation straight into the scanlines, the
compression choices (all standard PNGs a stock decoder reads), hashes from memory."""

from __future__ import annotations

import hashlib

import imagecodecs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from hol2lfd_qt.io import png
from hol2lfd_qt.io.writer import ViewWriter
from hol2lfd_qt.optics.kernels import postprocess
from hol2lfd_qt.optics.sweep_files import png_scanlines


def whole_array_quantise(image, bits):
    """NRSH's rule on the whole array at once (the definition the blocks must match)."""
    x = np.subtract(image, np.float32(np.min(image)), dtype=np.float32)
    m = np.float32(x.max())
    if m > 0:
        x /= m
    else:
        x[...] = 0
    x *= np.float32(2**bits - 1)
    x += np.float32(0.5)
    np.floor(x, out=x)
    return x.astype(np.uint8 if bits == 8 else np.uint16)


images = arrays(
    st.sampled_from([np.float32, np.float64]),
    st.tuples(st.integers(1, 40), st.integers(1, 30), st.sampled_from([1, 3])),
    elements=st.floats(-2.0, 5.0, width=32),
)


@settings(max_examples=60, deadline=None)
@given(images, st.sampled_from([8, 16]), st.integers(1, 300))
def test_blockwise_quantise_equals_the_whole_array_rule(image, bits, block):
    old = postprocess.QUANTISE_BLOCK
    postprocess.QUANTISE_BLOCK = block  # blocks of one row up to the whole image
    try:
        got = postprocess.quantise(image, bits)
        out = np.empty(image.shape, ">u2" if bits == 16 else np.uint8)
        postprocess.quantise(image, bits, out=out)
    finally:
        postprocess.QUANTISE_BLOCK = old
    want = whole_array_quantise(image, bits)
    assert got.dtype == want.dtype and np.array_equal(got, want)
    assert np.array_equal(out.astype(want.dtype), want)


def test_quantise_refuses_a_wrong_out():
    with pytest.raises(ValueError, match="shape"):
        postprocess.quantise(np.zeros((4, 4), np.float32), 16, out=np.empty((4, 5), np.uint16))


@pytest.mark.parametrize("shape", [(17, 23, 3), (9, 11), (9, 11, 1)])
def test_scanlines_of_a_float_view_encode_like_its_quantised_array(shape):
    rng = np.random.default_rng(3)
    image = rng.random(shape).astype(np.float32)
    lines = png_scanlines(image, 16)
    want = postprocess.quantise(image, 16)
    want = want[:, :, 0] if want.ndim == 3 and want.shape[2] == 1 else want
    for comp in ("auto", "stored", png.FAST_COMPRESSOR):
        assert png.encode_png(lines, compress=comp) == png.encode_png(want, compress=comp)


def speckle(n=96, seed=0):
    """A fully developed speckle pattern (what a diffuse object's view looks like)."""
    rng = np.random.default_rng(seed)
    return rng.exponential(size=(n, n, 3)).clip(0, 4) / 4


def dark_scene(n=96):
    """Bright spots on black (what a few points on a dark background look like)."""
    img = np.zeros((n, n, 3))
    img[20:30, 40:44] = 1.0
    img[60:62, 10:70] = 0.5
    return img


@pytest.mark.parametrize("comp", ["auto", "stored", "libdeflate-1", "libdeflate-6", "zlib-6"])
@pytest.mark.parametrize("scene", [speckle, dark_scene])
def test_every_compression_is_a_png_a_stock_decoder_reads(comp, scene, tmp_path):
    q = postprocess.quantise(scene(), 16)
    data = png.encode_png(q, compress=comp)
    assert np.array_equal(imagecodecs.png_decode(data), q)  # libpng: checks CRCs, zlib
    (tmp_path / "v.png").write_bytes(data)
    assert np.array_equal(png.read_png(tmp_path / "v.png"), q)


def test_auto_stores_speckle_and_deflates_a_dark_scene():
    speck = png.encode_png(postprocess.quantise(speckle(), 16), compress="auto")
    dark = png.encode_png(postprocess.quantise(dark_scene(), 16), compress="auto")
    raw = 96 * (96 * 6 + 1)
    assert len(speck) > raw  # stored blocks: the scanlines plus headers
    assert len(dark) < raw // 10
    assert png.auto_compressor(png.scanlines(postprocess.quantise(speckle(), 16))) == "stored"
    assert png.auto_compressor(png.scanlines(postprocess.quantise(dark_scene(), 16))) == (
        png.FAST_COMPRESSOR
    )


def test_auto_depends_on_the_image_only():
    q = postprocess.quantise(speckle(seed=5), 16)
    assert png.encode_png(q, compress="auto") == png.encode_png(q.copy(), compress="auto")


def test_writer_hashes_what_it_wrote(tmp_path):
    rng = np.random.default_rng(4)
    paths = [tmp_path / f"v{i}.png" for i in range(4)]
    with ViewWriter(threads=2) as w:
        for p in paths:
            w.png(p, rng.integers(0, 65535, (32, 40, 3), dtype=np.uint16))
    for p in paths:
        assert w.sha256[p] == hashlib.sha256(p.read_bytes()).hexdigest()
