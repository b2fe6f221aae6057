"""Scan-path videos (the CTC's dynamic mode) and Looking Glass quilt videos.

A scan-path video renders one CTC view per frame along a :class:`ScanPath` with the
reference engine, the clip limits of the first frame reused for every frame (and for the
decoded hologram of a side-by-side video), and encodes the frames with ffmpeg as H.264
with ``-qp 0`` (lossless coding, as NRSH does). ffmpeg comes from the ``imageio-ffmpeg``
package. Names follow NRSH: ``<prefix><cfg name>_nFrames<N>_at<fps>FPS.mp4``.

A quilt video has one quilt per frame (a Hol2LFD sweep at each frame's distance, the
first frame's clip levels reused), named ``<name>_qs<cols>x<rows>a<aspect>.mp4`` so
quilt players recognise it (docs/ctc.md, "Videos").
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from hol2lfd_qt.app.quilts import quilt_from_tiles, quilt_video_codec, view_to_tile
from hol2lfd_qt.app.views import sweep_views
from hol2lfd_qt.ctc.holograms import Viewpoint
from hol2lfd_qt.ctc.render import render_views
from hol2lfd_qt.errors import Hol2LFDError, ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.progress import CancelToken, Progress, check, relay

GREY = 128


class VideoError(Hol2LFDError):
    """ffmpeg is missing or failed (the message names the output file)."""


def video_name(
    cfg_name: str, n_frames: int, fps: float, *, prefix: str = "", suffix: str = ""
) -> str:
    """NRSH's video file name, e.g. ``dices16k_000_nFrames13_at10FPS.mp4``."""
    return f"{prefix}{cfg_name}_nFrames{n_frames}_at{fps:g}FPS{suffix}.mp4"


def to_uint8(image: np.ndarray) -> np.ndarray:
    """A uint16 (or float [0, 1]) image as 8-bit RGB (H, W, 3): round(x/257)."""
    a = np.asarray(image)
    if a.dtype == np.uint16:
        out = ((a.astype(np.uint32) + 128) // 257).astype(np.uint8)
    elif a.dtype == np.uint8:
        out = a
    else:
        out = np.clip(np.rint(a * 255.0), 0, 255).astype(np.uint8)
    if out.ndim == 2:
        out = out[:, :, None]
    if out.shape[2] == 1:
        out = np.repeat(out, 3, axis=2)
    return np.ascontiguousarray(out[:, :, :3])


def side_by_side(left: np.ndarray, right: np.ndarray, *, gap: int = 40) -> np.ndarray:
    """``left`` | grey gap of ``gap`` pixels | ``right`` (8-bit RGB of equal height)."""
    a, b = to_uint8(left), to_uint8(right)
    h = max(a.shape[0], b.shape[0])
    out = np.full((h, a.shape[1] + gap + b.shape[1], 3), GREY, dtype=np.uint8)
    out[: a.shape[0], : a.shape[1]] = a
    out[: b.shape[0], a.shape[1] + gap :] = b
    return out


class VideoWriter:
    """Frames (uint8 RGB, all one size) to an mp4 through ffmpeg, written atomically
    (a temporary file beside the target, renamed when ffmpeg has finished).

    ``lossless_rgb`` codes RGB itself (``libx264rgb -qp 0``: decoded frames equal the
    input exactly, fewer players know it); the default is NRSH's ``libx264 -qp 0`` in
    4:4:4 YUV (lossless coding of the colour-converted frames). ``codec`` (a
    :class:`~hol2lfd_qt.app.quilts.VideoCodec`, e.g. the quilt video rule's
    :func:`~hol2lfd_qt.app.quilts.quilt_video_codec`) gives the encoder, pixel format and
    options instead.
    """

    def __init__(
        self, path: str | Path, *, fps: float = 10.0, lossless_rgb: bool = False, codec=None
    ):
        if not 0 < fps <= 240:
            raise ParameterError(f"expected frames per second in (0, 240], got {fps}", field="fps")
        self.path = Path(path)
        self.fps = float(fps)
        self.lossless_rgb = bool(lossless_rgb)
        self.codec = codec
        self.frames = 0
        self._gen = None
        self._size = None
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix}")

    def _start(self, size: tuple[int, int]) -> None:
        try:
            import imageio_ffmpeg
        except ImportError:
            raise VideoError(f"{self.path}: ffmpeg needs the imageio-ffmpeg package") from None
        codec, pix = ("libx264rgb", "rgb24") if self.lossless_rgb else ("libx264", "yuv444p")
        params = ["-qp", "0", "-preset", "veryfast"]
        if self.codec is not None:
            codec, pix = self.codec.encoder, self.codec.pix_fmt
            params = list(self.codec.output_params)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._gen = imageio_ffmpeg.write_frames(
            str(self._tmp),
            size,
            fps=self.fps,
            codec=codec,
            pix_fmt_in="rgb24",
            pix_fmt_out=pix,
            quality=None,
            macro_block_size=1,
            output_params=params,
            ffmpeg_log_level="error",
        )
        self._gen.send(None)

    def add(self, frame: np.ndarray) -> None:
        f = to_uint8(frame)
        size = (f.shape[1], f.shape[0])
        if self._gen is None:
            if size[0] % 2 or size[1] % 2:
                raise ParameterError(f"frame size {size[0]}x{size[1]} must be even", field="frame")
            self._size = size
            self._start(size)
        elif size != self._size:
            raise ParameterError(
                f"frame {self.frames}: size {size} differs from {self._size}", field="frame"
            )
        try:
            self._gen.send(f)
        except (OSError, RuntimeError) as err:
            self.abort()
            raise VideoError(f"{self.path}: ffmpeg failed ({err})") from None
        self.frames += 1

    def close(self) -> Path:
        if self._gen is None:
            raise ParameterError("no frame to write", field="frames")
        try:
            self._gen.close()
        except (OSError, RuntimeError) as err:
            self.abort()
            raise VideoError(f"{self.path}: ffmpeg failed ({err})") from None
        self._gen = None
        self._tmp.replace(self.path)
        return self.path

    def abort(self) -> None:
        if self._gen is not None:
            try:
                self._gen.close()
            except Exception:  # noqa: BLE001 - ffmpeg already failed; the file is removed
                pass
            self._gen = None
        self._tmp.unlink(missing_ok=True)


def write_scan_video(
    hologram: Hologram,
    config: NRSHConfig,
    frames: list[Viewpoint],
    path: str | Path,
    *,
    fps: float = 10.0,
    decoded: Hologram | None = None,
    gap: int = 40,
    lossless_rgb: bool = False,
    cancel: CancelToken | None = None,
):
    """Render ``frames`` and write them as a video (a generator; ``drive`` it).

    With ``decoded``, each frame is original | grey gap | decoded, the decoded view
    rendered with the original's clip limits. Returns the path written; on error or
    cancel no partial file is left.

    Yields
    ------
    Progress
        "frame" per frame written.
    """
    writer = VideoWriter(path, fps=fps, lossless_rgb=lossless_rgb)
    clip = None
    try:
        for i, vp in enumerate(frames):
            check(cancel)
            res = yield from _one(hologram, config, vp, clip, cancel)
            clip = res.clip
            img = res.views[0].image
            if decoded is not None:
                dres = yield from _one(decoded, config, vp, clip, cancel)
                img = side_by_side(img, dres.views[0].image, gap=gap)
            writer.add(img)
            yield Progress("frame", i + 1, len(frames), vp.label(), payload=None)
        check(cancel)
        return writer.close()
    except BaseException:
        writer.abort()
        raise


def _one(hologram, config, vp, clip, cancel):
    """One frame's render (its events are not relayed: a frame is the unit)."""
    gen = render_views(hologram, config, [vp], clip=clip, cancel=cancel)
    return (yield from relay(gen, _quiet))


def _quiet(ev: Progress) -> None:
    """Swallow a sub-event (the frame is the unit of progress)."""
    return None


def write_quilt_video(
    hologram: Hologram,
    recipe,
    distances_m: list[float],
    path: str | Path,
    *,
    fps: float = 10.0,
    cancel: CancelToken | None = None,
):
    """One quilt per distance (the recipe's sweep at that distance) as a video (a
    generator; ``drive`` it). The first frame's clip levels are reused for every frame,
    so brightness does not pump. The codec is Looking Glass's rule for quilt videos
    (:func:`~hol2lfd_qt.app.quilts.quilt_video_codec`: H.264 below 8K, HEVC from 8192²,
    CRF 20). Returns the path written.

    Parameters
    ----------
    recipe : hol2lfd_qt.app.Recipe
        Config, sweep (angles, views, aperture, engine), quilt layout, colour, fit.
    distances_m : list of float
        One reconstruction distance per frame (m).
    """
    if not distances_m:
        raise ParameterError("no frame (empty distance list)", field="distances_m")
    layout = recipe.layout()
    to_tile = view_to_tile(layout, colour=recipe.colour, fit=recipe.quilt.fit)
    config = recipe.config
    writer = VideoWriter(path, fps=fps, codec=quilt_video_codec(layout.width, layout.height))
    try:
        for i, z in enumerate(distances_m):
            check(cancel)
            sweep = recipe.sweep.replace(distance_m=float(z))
            gen = sweep_views(hologram, config, sweep, cancel=cancel, reduce_image=to_tile)
            result = yield from relay(gen, _quiet)
            if i == 0:
                lo, hi = result.clip
                config = replace(config, extra={**config.extra, "clip_min": lo, "clip_max": hi})
            writer.add(quilt_from_tiles(result, layout))  # each view fitted as it was made
            yield Progress("frame", i + 1, len(distances_m), f"z = {z * 1e3:g} mm")
        check(cancel)
        return writer.close()
    except BaseException:
        writer.abort()
        raise
