"""Quilt videos take Looking Glass's codec rule (app.quilts.quilt_video_codec: H.264
below 8K, HEVC or VP9 from 8192², CRF 20); the scan videos stay NRSH's lossless H.264."""

from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest

from hol2lfd_qt.app import QuiltSpec, Recipe
from hol2lfd_qt.app.quilts import quilt_video_codec
from hol2lfd_qt.ctc import video
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.progress import drive


@pytest.fixture
def spy(monkeypatch):
    """imageio-ffmpeg's writer, recording what each video was asked to be coded with."""
    calls = []
    real = imageio_ffmpeg.write_frames

    def write_frames(path, size, **kw):
        calls.append({"size": size, **kw})
        return real(path, size, **kw)

    monkeypatch.setattr(imageio_ffmpeg, "write_frames", write_frames)
    return calls


def _recipe(ctc):
    z = ctc.objective.rec_dists_m[0]
    sweep = SweepParams(
        distance_m=z, h_range_deg=(-5, 5), cols=2, rows=1, aperture_deg=3, engine="reference"
    )
    return z, Recipe(
        name="tiny", config=ctc.config, sweep=sweep, quilt=QuiltSpec(width=128, height=96)
    )


def _meta(path):
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    gen.close()
    return meta


def test_a_small_quilt_video_is_h264_crf20_in_420(tiny, holo128, tmp_path, spy):
    ctc, _t, _n = tiny
    z, recipe = _recipe(ctc)
    path = drive(video.write_quilt_video(holo128, recipe, [z, 1.1 * z], tmp_path / "q.mp4"))
    want = quilt_video_codec(128, 96)
    assert want.name == "h264" and "20" in want.output_params
    (call,) = spy
    assert call["codec"] == "libx264" and call["pix_fmt_out"] == "yuv420p"
    assert call["output_params"] == list(want.output_params)
    meta = _meta(path)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")


def test_the_rules_choice_is_what_is_written(tiny, holo128, tmp_path, spy, monkeypatch):
    """The rule's HEVC (what 8192² gets), asked of a small quilt, is the file's codec."""
    ctc, _t, _n = tiny
    z, recipe = _recipe(ctc)
    hevc = quilt_video_codec(8192, 8192)
    assert hevc.name == "hevc"
    asked = []

    def rule(width, height, **kw):
        asked.append((width, height))
        return hevc

    monkeypatch.setattr(video, "quilt_video_codec", rule)
    path = drive(video.write_quilt_video(holo128, recipe, [z], tmp_path / "q.mp4"))
    assert asked == [(128, 96)]
    assert spy[0]["codec"] == "libx265" and spy[0]["output_params"] == list(hevc.output_params)
    assert _meta(path)["codec"].startswith("hevc")


def test_the_scan_video_stays_lossless(tmp_path, spy):
    w = video.VideoWriter(tmp_path / "s.mp4", fps=5)
    w.add(np.zeros((16, 16, 3), np.uint8))
    w.close()
    assert spy[0]["codec"] == "libx264" and spy[0]["pix_fmt_out"] == "yuv444p"
    assert spy[0]["output_params"][:2] == ["-qp", "0"]
