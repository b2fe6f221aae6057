"""Quilts carry the LKG JSON in EXIF UserComment (read back by a hand-written TIFF/EXIF
parser, independent of Pillow's writer, and by Pillow), and quilt videos get the codec
the vendor's rule gives (checked by encoding with ffmpeg and reading its stream back)."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.quilt import QuiltLayout, save_quilt
from hol2lfd_qt.quilt.io import lkg_metadata
from hol2lfd_qt.quilt.video_codec import h264_fits, quilt_video_codec


def exif_blob(path) -> bytes:
    """The TIFF structure inside a PNG eXIf chunk or a JPEG APP1 'Exif' segment."""
    data = path.read_bytes()
    if data.startswith(b"\x89PNG"):
        pos = 8
        while pos < len(data):
            (n,) = struct.unpack(">I", data[pos : pos + 4])
            kind = data[pos + 4 : pos + 8]
            if kind == b"eXIf":
                return data[pos + 8 : pos + 8 + n]
            pos += 12 + n
        raise AssertionError("no eXIf chunk")
    pos = 2
    while pos < len(data):
        marker, n = data[pos + 1], struct.unpack(">H", data[pos + 2 : pos + 4])[0]
        if marker == 0xE1 and data[pos + 4 : pos + 10] == b"Exif\x00\x00":
            return data[pos + 10 : pos + 2 + n]
        pos += 2 + n
    raise AssertionError("no APP1 Exif segment")


def tiff_tags(blob: bytes, offset: int) -> dict[int, bytes | int]:
    """One IFD's entries: tag -> value bytes (type 7 UNDEFINED) or the LONG value."""
    end = "<" if blob[:2] == b"II" else ">"
    (count,) = struct.unpack(end + "H", blob[offset : offset + 2])
    tags = {}
    for i in range(count):
        entry = blob[offset + 2 + 12 * i : offset + 14 + 12 * i]
        tag, kind, n = struct.unpack(end + "HHI", entry[:8])
        if tag == 0x9286:
            assert kind == 7  # UserComment is UNDEFINED (EXIF 2.3, 4.6.5)
        if kind == 7:  # UNDEFINED bytes, inline when 4 or fewer
            start = struct.unpack(end + "I", entry[8:])[0] if n > 4 else None
            tags[tag] = entry[8 : 8 + n] if start is None else blob[start : start + n]
        else:
            tags[tag] = struct.unpack(end + "I", entry[8:])[0]
    return tags


def user_comment(path) -> dict:
    blob = exif_blob(path)
    end = "<" if blob[:2] == b"II" else ">"
    assert struct.unpack(end + "H", blob[2:4])[0] == 42
    ifd0 = tiff_tags(blob, struct.unpack(end + "I", blob[4:8])[0])
    exif_ifd = tiff_tags(blob, ifd0[0x8769])
    comment = exif_ifd[0x9286]
    assert comment[:8] == b"ASCII\x00\x00\x00"  # the character code UserComment starts with
    return json.loads(comment[8:].decode("ascii"))


@pytest.mark.parametrize("ext", ["png", "jpg"])
def test_quilts_carry_the_lkg_json_in_exif_user_comment(tmp_path, ext):
    layout = QuiltLayout(11, 6, 11 * 8, 6 * 12, quilt_aspect=0.5625)
    path = save_quilt(tmp_path / f"go_qs11x6a0.5625.{ext}", np.zeros((72, 88, 3), np.uint8), layout)
    expected = {
        "LKGNumViews": 66,
        "LKGRows": 6,
        "LKGColumns": 11,
        "LKGAspect": 0.56,  # two decimals
        "LKGType": "Image",
    }
    assert user_comment(path) == expected
    from PIL import Image

    with Image.open(path) as image:
        image.load()
        raw = image.getexif().get_ifd(0x8769)[0x9286]
    assert json.loads(raw[8:]) == expected


def test_the_lkg_aspect_is_rounded_and_the_type_can_be_video():
    layout = QuiltLayout(8, 6, 3360, 3360, quilt_aspect=2 / 3)
    assert lkg_metadata(layout, "Video") == {
        "LKGNumViews": 48,
        "LKGRows": 6,
        "LKGColumns": 8,
        "LKGAspect": 0.67,
        "LKGType": "Video",
    }


@pytest.mark.parametrize(
    ("size", "codec"),
    [
        ((3360, 3360), "h264"),  # Portrait
        ((4096, 4096), "h264"),
        ((7680, 4320), "h264"),  # the 16" Gen3's reported quilt: 480 x 270 macroblocks
        ((8192, 4352), "h264"),  # H.264 level 6.2's largest frame, exactly
        ((8192, 4368), "hevc"),  # one macroblock row more
        ((5999, 5999), "hevc"),  # 375² = 140 625 macroblocks > 139 264
        ((8190, 8190), "hevc"),
        ((8192, 8192), "hevc"),  # the vendor's rule: 8K quilts are HEVC or VP9
        ((16384, 16384), "hevc"),
        ((16896, 512), "hevc"),  # 1056 macroblocks wide: over √(8 x 139 264) = 1055.5
    ],
)
def test_the_codec_rule(size, codec):
    chosen = quilt_video_codec(*size)
    assert chosen.name == codec and h264_fits(*size) == (codec == "h264")
    assert chosen.output_params[:2] == ("-crf", "20")  # the vendor's default


def test_vp9_when_asked_and_bad_arguments_refused():
    vp9 = quilt_video_codec(8192, 8192, large="vp9", crf=30)
    assert (vp9.encoder, vp9.extension, vp9.output_params[:2]) == (
        "libvpx-vp9",
        ".webm",
        ("-crf", "30"),
    )
    for kwargs in ({"crf": 52}, {"crf": True}, {"large": "av1"}):
        with pytest.raises(ParameterError):
            quilt_video_codec(64, 64, **kwargs)
    with pytest.raises(ParameterError):
        quilt_video_codec(0, 64)


@pytest.mark.parametrize("large", ["h264", "hevc", "vp9"])
def test_ffmpeg_takes_each_choice(tmp_path, large):
    """The encoder and its options are what ffmpeg accepts: encode 4 small frames with the
    choice made for a large quilt, and read the stream's codec back."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    chosen = (
        quilt_video_codec(64, 64) if large == "h264" else quilt_video_codec(8192, 8192, large=large)
    )
    path = tmp_path / f"q{chosen.extension}"
    writer = imageio_ffmpeg.write_frames(
        str(path),
        (64, 64),
        fps=10,
        codec=chosen.encoder,
        pix_fmt_out=chosen.pix_fmt,
        quality=None,
        macro_block_size=1,
        output_params=list(chosen.output_params),
        ffmpeg_log_level="error",
    )
    writer.send(None)
    for i in range(4):
        writer.send(np.full((64, 64, 3), 40 * i, np.uint8))
    writer.close()
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    reader.close()
    assert meta["codec"].startswith({"h264": "h264", "hevc": "hevc", "vp9": "vp9"}[large])
