"""NRSH 13 runs (docs/nrsh_port.md part 2 §9, §10): usage modes, absolute clip levels without
first-frame reuse, names with _LR, the dynamic mode's video and the complex mode."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.optics.engines.nrsh_run import nrsh_run, view_table
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.nrsh13 import RunOptions
from hol2lfd_qt.optics.kernels.postprocess import RunClipLevels


def _holo(n=32, seed=0):
    rng = np.random.default_rng(seed)
    f = (rng.standard_normal((n, n, 1)) + 1j * rng.standard_normal((n, n, 1))).astype(np.complex64)
    return Hologram(f, (1e-6, 1e-6), (532e-9,))


def _cfg(**kw):
    base = {
        "wlen": (532e-9,),
        "pixel_pitch": (1e-6,),
        "method": "asm",
        "bit_depth": 16,
        "name": "cfg",
    }
    return NRSHConfig(**{**base, **kw})


def test_view_tables_of_the_modes():
    assert view_table("exhaustive", [1, 2], 0, [10, 20], 0) == [
        (1, 10, 0, 0),
        (2, 10, 0, 0),
        (1, 20, 0, 0),
        (2, 20, 0, 0),
    ]
    assert view_table("individual", [1, 2, 3], 0, [10, 20, 30], [5]) == [
        (1, 10, 5, 0),
        (2, 20, 5, 0),
        (3, 30, 5, 0),
    ]
    with pytest.raises(ParameterError, match="mismatch in parameter list lengths, wrt. h_pos"):
        view_table("individual", [1, 2, 3], 0, [10, 20], 0)


def test_clip_lists_with_and_without_first_frame_reuse():
    cfg = _cfg()
    img = np.linspace(0, 10, 100, dtype=np.float32).reshape(10, 10, 1)
    lv = RunClipLevels([1.0, -0.5], [5.0, 8.0], 2, use_first_frame_reference=False)
    assert lv.levels(0, img, cfg) == (1.0, 5.0) and lv.levels(1, img, cfg) == (-0.5, 8.0)
    reuse = RunClipLevels([1.0, 2.0], [5.0, 8.0], 2)
    assert reuse.levels(0, img, cfg) == (1.0, 5.0) and reuse.levels(1, img, cfg) == (1.0, 5.0)
    pct = RunClipLevels(-1, -1, 1)
    assert pct.levels(0, img, cfg) == (0.0, 10.0)
    with pytest.raises(ParameterError, match="wrt. clip_min"):
        RunClipLevels([1.0, 2.0], [5.0], 3)


def test_absolute_levels_give_the_image_nrsh_writes(tmp_path):
    h = _holo()
    cfg = _cfg(hist_stretch=True)
    opts = RunOptions(
        usagemode="individual",
        clip_min=(0.5, 0.2),
        clip_max=(2.0, 3.0),
        use_first_frame_reference=False,
    )
    res = nrsh_run(h, cfg, distances=[1e-4, 2e-4], options=opts, out_dir=tmp_path)
    assert [p.name for p in res.paths] == ["cfg_0_0_0_0.0001.png", "cfg_0_0_0_0.0002.png"]
    for p, z, lo, hi in zip(res.paths, (1e-4, 2e-4), (0.5, 0.2), (2.0, 3.0), strict=True):
        a = np.abs(prop.asm(h.channel(0), pitch=h.pitch, wavelength_m=532e-9, distance_m=z))
        x = (np.clip(a, lo, hi) - lo) / (hi - lo)
        x = (x - x.min()) / (x - x.min()).max() * 65535
        expect = np.floor(x + 0.5).astype(np.int64)
        got = read_png(p).astype(np.int64).reshape(expect.shape)
        assert np.mean(np.abs(got - expect) <= 2) >= 0.99
    assert res.clip_min == [0.5, 0.2] and res.clip_max == [2.0, 3.0]


def test_dr_views_are_named_lr_and_resized(tmp_path):
    h = _holo(64)
    with pytest.warns(UserWarning, match="angle-based apertures are ignored"):
        res = nrsh_run(
            h,
            _cfg(),
            distances=1e-3,
            apertures=2.0,
            options=RunOptions(resize_fun="DR"),
            out_dir=tmp_path,
        )
    assert res.paths[0].name == "cfg_0_0_[64x64]_0.001_LR.png"
    assert res.images[0].shape[0] < 64


def test_dynamic_mode_makes_the_video_and_removes_its_frames(tmp_path):
    mine = tmp_path / "fID_keep.txt"
    mine.write_text("a user's file starting with f")
    res = nrsh_run(
        _holo(),
        _cfg(bit_depth=8),
        distances=[1e-4, 2e-4, 3e-4],
        options=RunOptions(usagemode="dynamic", fps=5),
        out_dir=tmp_path,
    )
    mp4, log = res.paths
    assert mp4.name == "cfg_nFrames3_at5FPS.mp4" and mp4.stat().st_size > 0
    assert log.read_text().splitlines()[0] == "fID0001_cfg_0_0_0_0.0001"
    assert not list(tmp_path.glob("fID0*.png")) and mine.exists()


def test_complex_mode_saves_the_field_and_inverse_undoes_forward(tmp_path):
    n = 32
    y, x = np.mgrid[:n, :n] - n / 2
    f = np.exp(-(x**2 + y**2) / 40.0).astype(np.complex64)[:, :, None]
    h = Hologram(f, (1e-6, 1e-6), (532e-9,))
    cfg = _cfg(save_as_mat=True, zero_pad=True)
    fwd = nrsh_run(
        h, cfg, distances=[5e-5], out_dir=tmp_path, options=RunOptions(usagemode="complex")
    )
    np.testing.assert_allclose(
        fwd.field[:, :, 0],
        prop.asm(f[:, :, 0], pitch=(1e-6, 1e-6), wavelength_m=532e-9, distance_m=5e-5),
        atol=1e-6,
    )
    from scipy.io import loadmat

    assert loadmat(fwd.paths[0])["u"].shape == (n, n)
    back = nrsh_run(
        Hologram(fwd.field.astype(np.complex64), (1e-6, 1e-6), (532e-9,)),
        cfg,
        distances=[5e-5],
        out_dir=tmp_path / "b",
        options=RunOptions(usagemode="complex", direction="inverse"),
    )
    np.testing.assert_allclose(np.abs(back.field[:, :, 0]), np.abs(f[:, :, 0]), atol=1e-3)


def test_dr_with_the_default_aperture_is_refused_before_work(tmp_path):
    with pytest.raises(ParameterError, match="default full aperture"):
        nrsh_run(
            _holo(),
            _cfg(),
            distances=1e-3,
            apertures=(0, 0),
            options=RunOptions(resize_fun="DR"),
            out_dir=tmp_path / "x",
        )
    assert not (tmp_path / "x").exists()


def test_dynamic_fps_must_be_a_positive_integer(tmp_path):
    with pytest.raises(ParameterError, match="fps must be a positive integer"):
        nrsh_run(_holo(), _cfg(), distances=[1e-4], out_dir=tmp_path,
                 options=RunOptions(usagemode="dynamic", fps=0))  # fmt: skip
    assert not list(tmp_path.iterdir())


def test_video_log_repeats_nrsh_linear_indexing(tmp_path):
    zs = [1e-4, 2e-4, 3e-4, 4e-4, 5e-4]
    res = nrsh_run(_holo(16), _cfg(bit_depth=8), distances=zs, out_dir=tmp_path,
                   options=RunOptions(usagemode="dynamic"))  # fmt: skip
    lines = res.paths[1].read_text().splitlines()
    assert len(lines) == 5
    assert lines[3] == "fID0004_cfg_0_0_0_0.0001" and lines[4] == "fID0005_cfg_0_0_0_0.0002"
