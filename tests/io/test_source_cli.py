"""The routes through the CLI on every hologram format, the files written by independent
writers (hdf5storage v7.3 in MATLAB-compatible mode, scipy v5/v7, numpy, Pillow BMP):
``render --hologram`` gives the same PNG bytes as ``render --real --imag`` on the EXR pair
of the same field; ``info FILE``, ``focus --hologram``, a batch job with ``hologram``;
errors are one line naming the file or flag."""

from __future__ import annotations

import json

import hdf5storage
import numpy as np
import pytest
import scipy.io
from PIL import Image
from tests.io.mat_cases import MAT_CASES, mat_value

from hol2lfd_qt.cli import main
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.synth import PointSource, point_cloud_hologram, scaled_distance

N = 64
PITCH = 1e-6
WL = (633e-9, 532e-9, 460e-9)
Z = scaled_distance(N, pitch_m=PITCH)


@pytest.fixture
def pair(tmp_path):
    """A 64² RGB point hologram as an EXR pair, its config, and its field."""
    holo = point_cloud_hologram(
        [PointSource(-4 * PITCH, 2 * PITCH, Z), PointSource(6 * PITCH, 0, 1.2 * Z)],
        shape=(N, N),
        pitch_m=PITCH,
        wavelengths_m=WL,
        name="pts",
    )
    write_pair(holo, tmp_path, name="pts")
    cfg = tmp_path / "pts_000.txt"
    save_config(
        NRSHConfig(wlen=WL, pixel_pitch=(PITCH, PITCH), zero_pad=True, perc_clip=True,
                   perc_value=99, hist_stretch=True, bit_depth=16, name="pts_000"),
        cfg,
    )  # fmt: skip
    return tmp_path, cfg, holo.field


def _write(fmt: str, folder, field: np.ndarray):
    """The field in ``fmt``, by an independent writer; returns the path to open."""
    if fmt == "mat73":
        p = folder / "CGH_pts.mat"
        cgh = {"Hol": field.astype(np.complex128),
               "setup": {"pp": np.array([PITCH, PITCH]), "wlen": np.array(WL)}}  # fmt: skip
        hdf5storage.savemat(str(p), {"CGH": cgh}, format="7.3", matlab_compatible=True)
    elif fmt == "mat73single":
        p = folder / "u1_pts.mat"
        hdf5storage.savemat(str(p), {"data": field}, format="7.3", matlab_compatible=True)
    elif fmt in ("mat5", "mat7"):
        p = folder / f"{fmt}.mat"
        scipy.io.savemat(p, {"H": field.astype(np.complex128)}, do_compression=fmt == "mat7")
    elif fmt == "npy":
        p = folder / "pts.npy"
        np.save(p, field)
    else:
        p = folder / "pts.npz"
        np.savez_compressed(p, field=field, other=np.zeros(3))
    return p


def _render(args, out):
    return main(["render", *args, "--distance", str(Z), "--aperture", "0", "-o", str(out)])


@pytest.mark.parametrize("fmt", ["mat73", "mat73single", "mat5", "mat7", "npy", "npz"])
def test_render_hologram_file_equals_the_exr_pair(pair, fmt):
    folder, cfg, field = pair
    assert _render(["--real", str(folder / "pts_real.exr"), "--imag", str(folder / "pts_imag.exr"),
                    "--config", str(cfg)], folder / "exr.png") == 0  # fmt: skip
    path = _write(fmt, folder, field)
    extra = ["--variable", "field"] if fmt == "npz" else []
    assert _render(["--hologram", str(path), *extra, "--config", str(cfg)], folder / "f.png") == 0
    assert (folder / "f.png").read_bytes() == (folder / "exr.png").read_bytes()


def test_render_bmp_families(pair, tmp_path):
    """b<>com 8-bit ampli/phase and WUT R/G/B BMPs (Pillow) render; the 8-bit pair
    renders as the EXR pair of its quantised field does."""
    folder, cfg, field = pair
    amp = np.abs(field) / np.abs(field).max()
    a8 = np.round(amp * 255).astype(np.uint8)
    p8 = np.round((np.angle(field) % (2 * np.pi)) / (2 * np.pi) * 255).astype(np.uint8) % 255
    Image.fromarray(a8).save(folder / "pts8_ampli.bmp")
    Image.fromarray(p8).save(folder / "pts8_phase.bmp")
    q = (a8 / 255) * np.exp(1j * 2 * np.pi * p8.astype(float) / 255)
    write_pair(Hologram(field=q, pitch=PITCH, wavelengths=WL, name="q"), folder, name="q")
    assert _render(["--hologram", str(folder / "pts8_ampli.bmp"), "--config", str(cfg)],
                   folder / "b8.png") == 0  # fmt: skip
    assert _render(["--real", str(folder / "q_real.exr"), "--imag", str(folder / "q_imag.exr"),
                    "--config", str(cfg)], folder / "q.png") == 0  # fmt: skip
    assert (folder / "b8.png").read_bytes() == (folder / "q.png").read_bytes()
    for i, c in enumerate("RGB"):
        Image.fromarray(a8[:, :, i]).save(folder / f"wut_{c}.bmp")
    wut_cfg = folder / "wut_000.txt"  # WUT display aligns its colours: it needs the radius
    wut_cfg.write_text(cfg.read_text() + "ref_wave_rad : 1.06\n")
    assert _render(["--hologram", str(folder / "wut_B.bmp"), "--config", str(wut_cfg)],
                   folder / "wut.png") == 0  # fmt: skip
    assert Image.open(folder / "wut.png").size == (N, N)


def test_info_single_file_shows_the_dataset_card(pair, capsys):
    folder, cfg, field = pair
    path = _write("mat73", folder, field)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "family       interfere" in out and "mat-v7.3, variable CGH.Hol" in out
    assert "in the file  pitch 1, 1 um, wavelengths 633, 532, 460 nm" in out
    assert main(["info", str(path), "--json", "--config", str(cfg)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["dataset"]["family"] == "interfere" and d["width"] == N and d["channels"] == 3
    # an EXR pair as before (no card), and one EXR alone (its partner found)
    assert main(["info", str(folder / "pts_real.exr"), str(folder / "pts_imag.exr")]) == 0
    assert "family" not in capsys.readouterr().out
    assert main(["info", str(folder / "pts_imag.exr")]) == 0
    assert "format       exr-pair" in capsys.readouterr().out


def test_errors_are_one_line(pair, capsys):
    folder, cfg, field = pair
    path = _write("mat73", folder, field)
    other = folder / "other_000.txt"
    save_config(NRSHConfig(wlen=WL, pixel_pitch=(2e-6, 2e-6), name="other_000"), other)
    assert _render(["--hologram", str(path), "--config", str(other)], folder / "x.png") == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(path) in err and "other_000.txt" in err and "pitch" in err
    assert _render(["--hologram", str(path), "--real", str(path), "--imag", str(path),
                    "--config", str(cfg)], folder / "x.png") == 2  # fmt: skip
    assert "--hologram" in capsys.readouterr().err
    assert _render(["--hologram", str(path), "--variable", "nope", "--config", str(cfg)],
                   folder / "x.png") == 2  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert "no array variable 'nope'" in err and "\n" not in err
    assert _render(["--hologram", str(path), "--family", "bogus", "--config", str(cfg)],
                   folder / "x.png") == 2  # fmt: skip
    assert "unknown family 'bogus'" in capsys.readouterr().err


def test_focus_and_batch_take_a_hologram_file(pair, tmp_path, capsys):
    folder, cfg, field = pair
    path = _write("mat5", folder, field)
    zr = [str(0.8 * Z), str(1.3 * Z)]
    assert main(["focus", "--hologram", str(path), "--config", str(cfg), "--z-range", *zr]) == 0
    via_mat = capsys.readouterr().out
    assert main(["focus", str(folder / "pts_real.exr"), str(folder / "pts_imag.exr"),
                 "--config", str(cfg), "--z-range", *zr]) == 0  # fmt: skip
    assert capsys.readouterr().out == via_mat
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(f"""
format = 1
[[job]]
name = "fromfile"
hologram = "{path}"
config = {{ file = "{cfg}" }}
sweep = {{ distance_m = {Z}, cols = 2, rows = 1, aperture_deg = 2.0, h_range_deg = [-1.0, 1.0] }}
quilt = {{ width = 64, height = 32 }}
""")
    assert main(["batch", str(jobs), "-o", str(tmp_path / "out")]) == 0
    assert list((tmp_path / "out").rglob("*_qs2x1a*.png"))
    report = json.loads(next((tmp_path / "out").rglob("*report*.json")).read_text())
    assert str(path) in json.dumps(report)


@pytest.mark.parametrize("writer,fname,variables,variable,family", MAT_CASES)
def test_info_names_every_family_of_the_database(
    tmp_path, capsys, writer, fname, variables, variable, family
):
    """``hol2lfd info FILE`` on each family's .mat layout (hdf5storage v7.3 / scipy v7)."""
    data = {k: mat_value(v) for k, v in variables.items()}
    p = tmp_path / fname
    if writer == "73":
        hdf5storage.savemat(str(p), data, format="7.3", matlab_compatible=True)
    else:
        scipy.io.savemat(p, data, do_compression=True)
    assert main(["info", str(p), "--json"]) == 0
    card = json.loads(capsys.readouterr().out)["dataset"]
    assert (card["variable"], card["family"]) == (variable, family)
    assert card["format"] == ("mat-v7.3" if writer == "73" else "mat-v5")
