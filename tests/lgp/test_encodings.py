"""Fast quilt encodings: libdeflate-1 and stored PNG, and the raw 24-bit BMP the service
reads; each decoded by Pillow (an independent reader) to the same pixels, and shown by the
mocks."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.interface import ENCODINGS, encode_quilt
from hol2lfd_qt.lgp.mock import MockBridge, MockService
from hol2lfd_qt.lgp.service import ServiceDisplay
from hol2lfd_qt.quilt import QuiltLayout

LAYOUT = QuiltLayout(4, 3, 4 * 21, 3 * 15, quilt_aspect=0.75)  # odd row bytes: BMP padding


@pytest.fixture
def quilt():
    rng = np.random.default_rng(11)
    return rng.integers(0, 256, (LAYOUT.height, LAYOUT.width, 3), dtype=np.uint8)


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_each_encoding_decodes_to_the_same_pixels(quilt, encoding):
    data = encode_quilt(quilt, encoding)
    with Image.open(io.BytesIO(data)) as image:
        assert image.format == ("BMP" if encoding == "bmp" else "PNG")
        assert np.array_equal(np.asarray(image.convert("RGB")), quilt)
    if encoding == "stored":
        assert len(data) > quilt.nbytes  # stored blocks: no compression at all
    if encoding == "bmp":
        assert len(data) == 54 + LAYOUT.height * ((3 * LAYOUT.width + 3) // 4 * 4)


def test_an_unknown_encoding_is_refused(quilt):
    with pytest.raises(ParameterError, match="expected one of"):
        encode_quilt(quilt, "webp")


@pytest.mark.parametrize("encoding", ["bmp", "stored", "libdeflate-1"])
def test_the_service_mock_shows_each_encoding(quilt, encoding):
    with MockService() as mock, ServiceDisplay(mock.address) as lkg:
        lkg.show(quilt, LAYOUT, encoding=encoding)
        shown = mock.received[-1]
    assert shown.verb == "show" and shown.error == 0
    assert np.array_equal(shown.image, quilt)


@pytest.mark.parametrize("encoding", ["stored", "libdeflate-1"])
def test_the_bridge_gets_a_fast_png_file(quilt, encoding):
    with MockBridge() as mock, BridgeDisplay(mock.address, events=mock.events_address) as lkg:
        lkg.show(quilt, LAYOUT, encoding=encoding)
        uri = mock.playlists[lkg.playlist][0]["uri"]
        assert lkg.shown is not None
    with Image.open(uri) as image:
        assert np.array_equal(np.asarray(image), quilt)
    assert uri.endswith("_qs4x3a0.75.png")
