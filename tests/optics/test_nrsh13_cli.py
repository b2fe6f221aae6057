"""``hol2lfd render`` with NRSH 13's options: --resize-fun DR (with and without
--target-res), --clip-min/--clip-max; the image is what NRSH writes for the same call, bad
combinations are one line and exit 2 before any work, the log says why the reference
engine runs."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from hol2lfd_qt.cli import main
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.optics.kernels import dc_filter, lowres, wut
from hol2lfd_qt.optics.kernels import fresnel as fres
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.postprocess import quantise

N, P, LAM, Z = 128, 1e-6, 532e-9, 1e-3


def _nrsh_q(x, bits=16):
    """NRSH's quantisation in float64: (x − min)/max(x − min)·(2^b − 1), half away."""
    x = x - x.min()
    return np.floor(x / x.max() * (2**bits - 1) + 0.5).astype(np.int64)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("nrsh13")
    rng = np.random.default_rng(11)
    f = (rng.standard_normal((N, N, 1)) + 1j * rng.standard_normal((N, N, 1))).astype(np.complex64)
    holo = Hologram(f, (P, P), (LAM,), name="rnd")
    real, imag = write_pair(holo, d, name="rnd")
    cfg = d / "rnd_000.txt"
    save_config(NRSHConfig(wlen=(LAM,), pixel_pitch=(P,), bit_depth=16, hist_stretch=True), cfg)
    return d, holo, ["--real", str(real), "--imag", str(imag), "--config", str(cfg)]


def test_dr_render_is_the_resized_view(files, tmp_path, capsys):
    d, holo, args = files
    rc = main(
        [
            "render",
            *args,
            "--distance",
            str(Z),
            "--aperture",
            "64x64",
            "--resize-fun",
            "dr",
            "-o",
            str(tmp_path),
        ]
    )
    assert rc == 0
    out = capsys.readouterr()
    assert "engine: reference (the reference engine runs the low-resolution mode" in out.err
    png = tmp_path / "rnd_000_0_0_[64x64]_0.001_LR.png"
    assert png.exists()
    win = np.zeros((N, N), bool)
    win[32:96, 32:96] = True
    a = np.abs(
        prop.asm(np.where(win, holo.channel(0), 0), pitch=(P, P), wavelength_m=LAM, distance_m=Z)
    )
    rho = lowres.aperture_ratio(wlen=(LAM,), distance_m=Z, pixel_pitch=(P,), aperture_px=(64, 64))
    expect = _nrsh_q(lowres.fourier_resize(a, rho))
    got = read_png(png).astype(np.int64).reshape(expect.shape)
    assert np.mean(np.abs(got - expect) <= 2) >= 0.99


def test_target_res_render(files, tmp_path):
    _, _, args = files
    out = tmp_path / "t.png"
    with pytest.warns(UserWarning, match="angle-based apertures are ignored"):
        rc = main(
            [
                "render",
                *args,
                "--distance",
                "0.001",
                "--resize-fun",
                "DR",
                "--target-res",
                "48",
                "48",
                "-o",
                str(out),
            ]
        )
    assert rc == 0 and read_png(out).shape[:2] == (48, 48)


def test_absolute_clip_levels_through_the_usual_route(files, tmp_path, capsys):
    _, holo, args = files
    out = tmp_path / "c.png"
    rc = main(
        [
            "render",
            *args,
            "--distance",
            str(Z),
            "--clip-min",
            "0.5",
            "--clip-max",
            "2",
            "--engine",
            "reference",
            "-o",
            str(out),
        ]
    )
    assert rc == 0 and "engine: reference (" not in capsys.readouterr().err
    a = np.abs(prop.asm(holo.channel(0), pitch=(P, P), wavelength_m=LAM, distance_m=Z))
    expect = _nrsh_q((np.clip(a, 0.5, 2.0) - 0.5) / 1.5)
    got = read_png(out).astype(np.int64).reshape(expect.shape)
    assert np.mean(np.abs(got - expect) <= 2) >= 0.99
    # without the levels the picture differs (the percentile path)
    rc = main(["render", *args, "--distance", str(Z), "-o", str(tmp_path / "p.png")])
    assert rc == 0 and not np.array_equal(read_png(tmp_path / "p.png"), read_png(out))


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--resize-fun", "DR", "--aperture", "64x64", "--engine", "fast"], "fast engine"),
        (["--clip-min", "0.5"], "--clip-min and --clip-max together"),
        (
            ["--resize-fun", "DR", "--target-res", "48", "48", "--distance", "1e-5"],
            "insufficient diffraction",
        ),
        (["--resize-fun", "bicubic"], "invalid choice"),
    ],
)
def test_bad_combinations_are_one_line(files, tmp_path, capsys, extra, needle):
    _, _, args = files
    argv = ["render", *args, "--distance", str(Z), *extra, "-o", str(tmp_path / "x.png")]
    if extra.count("--distance"):
        argv = ["render", *args, *extra, "-o", str(tmp_path / "x.png")]
    if needle == "invalid choice":
        with pytest.raises(SystemExit):
            main(argv)
    elif "--target-res" in extra:
        with pytest.warns(UserWarning, match="angle-based apertures are ignored"):
            assert main(argv) == 2
    else:
        assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


def test_family_tag_runs_the_wut_steps(tmp_path, capsys):
    from hol2lfd_qt.commands import nrsh13

    rng = np.random.default_rng(5)
    f = rng.random((32, 40, 3)) * 255
    holo = Hologram(
        f, (3.45e-6, 3.45e-6), (632.8e-9, 532e-9, 460e-9), kind="real", family="wut_disp"
    )
    cfg = NRSHConfig(
        wlen=holo.wavelengths,
        pixel_pitch=(3.45e-6,),
        method="fourier-fresnel",
        ref_wave_rad=1.06,
        bit_depth=8,
        extra={"dc_filter_type": "wut", "dc_filter_size": (0.15,), "img_flt": "L"},
        name="doll",
    )
    ns = argparse.Namespace(
        out=tmp_path, family=None, resize_fun=None, target_res=None, clip_min=None, clip_max=None
    )
    rc, _, _ = nrsh13.render_view(
        ns,
        cfg,
        holo,
        distance_m=0.5,
        h=0.0,
        v=0.0,
        aperture=0.0,
        engine="auto",
        float64_phase=False,
    )
    assert rc == 0 and "DC filter" in capsys.readouterr().err
    png = tmp_path / "doll_0_0_0_0.5.png"
    got = read_png(png).astype(np.int64)
    amp = []
    for c in range(3):
        u = fres.fourier_fresnel(
            holo.as_complex().channel(c),
            pitch=holo.pitch,
            wavelength_m=holo.wavelengths[c],
            distance_m=0.5,
            ref_wave_rad=1.06,
        )
        amp.append(np.abs(dc_filter.apply_dc_filter(u.astype(np.complex128), "wut", 0.15)))
    a = np.stack(amp, axis=2)
    a = wut.twin_filter(
        wut.colour_align(a, wlen=holo.wavelengths, ref_wave_rad=1.06, pixel_pitch=3.45e-6), "L"
    )
    expect = quantise(a.astype(np.float32), 8).astype(np.int64)
    assert got.shape == expect.shape == (32, 20, 3)
    assert np.mean(np.abs(got - expect) <= 2) >= 0.99


def test_binary_hologram_takes_the_usual_route_with_the_fast_engine(tmp_path, capsys):
    from hol2lfd_qt.commands import nrsh13

    bits = np.random.default_rng(1).random((32, 32, 1)) > 0.5
    holo = Hologram(bits, (P, P), (LAM,), kind="binary", family="bcom32_bin")
    cfg = NRSHConfig(wlen=(LAM,), pixel_pitch=(P,), extra={"offaxisfilter": "h"})
    ns = argparse.Namespace(out=tmp_path, family=None, resize_fun=None, target_res=None,
                            clip_min=None, clip_max=None)  # fmt: skip
    rc, h2, _ = nrsh13.render_view(ns, cfg, holo, distance_m=Z, h=0.0, v=0.0, aperture=0.0,
                                   engine="fast", float64_phase=False)  # fmt: skip
    assert rc is None and h2.kind == "complex" and h2.shape == (16, 32)
    assert "binary pre-filter applied to the hologram (any engine)" in capsys.readouterr().err
