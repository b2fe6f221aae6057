"""Which codec a quilt video takes (docs/looking_glass.md, "Quilt videos").

Looking Glass's encoding guide: quilts of 8K (8192 × 8192) must be HEVC or VP9, because
H.264's levels stop below that size; H.264 is fine for smaller quilts; ffmpeg with CRF 20
is the starting point. The size test here is H.264's own limit (level 6.2: at most
139 264 macroblocks of 16 × 16 pixels a frame, each side at most √(8 × 139 264)
macroblocks), so a quilt too large for H.264 players never gets H.264: 8192² and
8190² go to HEVC/VP9, and so does the 16″ Gen3's 5999² (35.99 Mpx, just above H.264's
35.65 Mpx); 4096², 3360² and 7680 × 4320 stay H.264.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hol2lfd_qt.errors import ParameterError

#: H.264 level 6.2's largest frame, in 16 × 16 macroblocks.
H264_MAX_MACROBLOCKS = 139_264
#: The vendor's starting point.
DEFAULT_CRF = 20


@dataclass(frozen=True)
class VideoCodec:
    """An ffmpeg encoder choice for a quilt video.

    Attributes
    ----------
    name : str
        ``h264``, ``hevc`` or ``vp9``.
    encoder : str
        ffmpeg encoder (``libx264``, ``libx265``, ``libvpx-vp9``).
    pix_fmt : str
        Output pixel format (``yuv420p``: what players decode).
    output_params : tuple of str
        ffmpeg options after the encoder (CRF and the encoder's own).
    extension : str
        ``.mp4`` (H.264, HEVC tagged ``hvc1`` for Apple players) or ``.webm`` (VP9).
    """

    name: str
    encoder: str
    pix_fmt: str
    output_params: tuple[str, ...]
    extension: str


def h264_fits(width: int, height: int) -> bool:
    """Whether a ``width`` × ``height`` frame is within H.264 level 6.2.

    Parameters
    ----------
    width, height : int
        Frame size (pixels).

    Returns
    -------
    bool
    """
    mb_w, mb_h = math.ceil(width / 16), math.ceil(height / 16)
    side = math.sqrt(8 * H264_MAX_MACROBLOCKS)
    return mb_w * mb_h <= H264_MAX_MACROBLOCKS and max(mb_w, mb_h) <= side


def quilt_video_codec(
    width: int, height: int, *, crf: int = DEFAULT_CRF, large: str = "hevc"
) -> VideoCodec:
    """The codec for a quilt video of ``width`` × ``height`` pixels.

    Parameters
    ----------
    width, height : int
        Quilt size (pixels).
    crf : int
        Constant rate factor, 0..51 (default 20, the vendor's).
    large : {"hevc", "vp9"}
        The codec for quilts too large for H.264.

    Returns
    -------
    VideoCodec

    Raises
    ------
    ParameterError
        Bad size, CRF or ``large``.

    Examples
    --------
    >>> quilt_video_codec(3360, 3360).encoder
    'libx264'
    >>> quilt_video_codec(8192, 8192).name
    'hevc'
    """
    if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
        raise ParameterError(f"expected a positive size, got {width!r} x {height!r}", field="size")
    if isinstance(crf, bool) or not isinstance(crf, int) or not 0 <= crf <= 51:
        raise ParameterError(f"expected a CRF 0..51, got {crf!r}", field="crf")
    if large not in ("hevc", "vp9"):
        raise ParameterError(f"expected 'hevc' or 'vp9', got {large!r}", field="codec")
    if h264_fits(width, height):
        params = ("-crf", str(crf), "-preset", "medium")
        return VideoCodec("h264", "libx264", "yuv420p", params, ".mp4")
    if large == "hevc":
        params = ("-crf", str(crf), "-preset", "medium", "-tag:v", "hvc1")
        return VideoCodec("hevc", "libx265", "yuv420p", params, ".mp4")
    params = ("-crf", str(crf), "-b:v", "0", "-row-mt", "1")
    return VideoCodec("vp9", "libvpx-vp9", "yuv420p", params, ".webm")
