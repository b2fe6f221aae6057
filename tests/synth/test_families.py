"""``hol2lfd synth --family``: each family's file layout, read back by independent readers
(hdf5storage for v7.3, Pillow for BMP) and by the project's source, with the config's
sampling agreeing with what the file carries."""

from __future__ import annotations

import json

import hdf5storage
import numpy as np
import pytest
from PIL import Image

from hol2lfd_qt.cli import main
from hol2lfd_qt.io.nrsh_config import load_config
from hol2lfd_qt.io.source import open_source
from hol2lfd_qt.synth.families import SPECS, SYNTH_FAMILIES, family_field, write_family

LAYOUT = {
    "bcom": ("exr-pair", "bcom32", "complex", ["bcom32_real.exr", "bcom32_imag.exr"]),
    "interfere": ("mat-v7.3", "interfere", "complex", ["interfere32.mat"]),
    "emergimg": ("mat-v7.3", "emergimg", "complex", ["emergimg32.mat"]),
    "wut": ("bmp-wut", "wut_disp", "real", ["wut32_R.bmp", "wut32_G.bmp", "wut32_B.bmp"]),
    "binary": ("mat-v7.3", "bcom32_bin", "binary", ["binary32.mat"]),
}


@pytest.mark.parametrize("family", SYNTH_FAMILIES)
def test_synth_family_cli_writes_the_family_layout(tmp_path, capsys, family):
    assert main(["synth", str(tmp_path), "--family", family, "--size", "32"]) == 0
    out = capsys.readouterr().out
    fmt, tag, kind, names = LAYOUT[family]
    assert f"family tag: {tag}" in out
    for n in names:
        assert (tmp_path / n).is_file(), n
    cfg = load_config(tmp_path / f"{family}32_000.txt")
    spec = SPECS[family]
    assert cfg.wlen == spec.wavelengths_m and cfg.pixel_pitch == (spec.pitch_m, spec.pitch_m)
    first = tmp_path / names[-1]
    src = open_source(first)
    assert (src.format, src.family, src.kind) == (fmt, tag, kind)
    holo = src.load(cfg)
    assert holo.shape == (32, 32) and holo.channels == len(spec.wavelengths_m)
    assert main(["info", str(first), "--config", str(cfg.path), "--json"]) == 0
    card = json.loads(capsys.readouterr().out)["dataset"]
    assert card["family"] == tag and card["format"] == fmt


def test_interfere_and_emergimg_read_by_hdf5storage(tmp_path):
    r = write_family("interfere", tmp_path, size=16)
    d = hdf5storage.loadmat(str(r["files"][0]))
    obj, _ = family_field("interfere", 16)
    hol = d["CGH"]["Hol"][0]
    assert hol.shape == (16, 16, 3) and np.allclose(hol, obj, atol=1e-6)
    assert np.allclose(d["CGH"]["setup"][0]["pp"], [[1e-6, 1e-6]])
    r = write_family("emergimg", tmp_path, size=16)
    d = hdf5storage.loadmat(str(r["files"][0]))
    assert d["u1"].shape == (16, 16) and float(np.squeeze(d["pitch"])) == 2.2e-6
    assert float(np.squeeze(d["lambda"])) == 632.8e-9


def test_binary_is_logical_and_the_sign_of_the_interference_term(tmp_path):
    r = write_family("binary", tmp_path, size=16)
    d = hdf5storage.loadmat(str(r["files"][0]))
    assert d["Hbin"].dtype == np.bool_ and d["Hbin"].shape == (16, 16, 3)
    obj, _ = family_field("binary", 16)
    x = np.arange(16) - 8
    term = (obj * np.exp(-2j * np.pi * x / 4)[None, :, None]).real
    assert np.array_equal(d["Hbin"], term > 0)
    assert 0.2 < d["Hbin"].mean() < 0.8


def test_wut_bmps_are_8_bit_off_axis_intensity(tmp_path):
    r = write_family("wut", tmp_path, size=16)
    planes = [np.asarray(Image.open(p)) for p in r["files"]]
    assert [p.dtype for p in planes] == [np.uint8] * 3
    obj, _ = family_field("wut", 16)
    x = np.arange(16) - 8
    ref = np.exp(2j * np.pi * x / 4)[None, :]
    i0 = np.abs(obj[:, :, 0] / np.abs(obj).max() + ref) ** 2
    assert np.array_equal(planes[0], np.round(255 * i0 / i0.max()).astype(np.uint8))


def test_synth_family_size_must_be_a_multiple_of_4(tmp_path, capsys):
    assert main(["synth", str(tmp_path), "--family", "binary", "--size", "30"]) == 2
    assert "--size: expected a multiple of 4" in capsys.readouterr().err
