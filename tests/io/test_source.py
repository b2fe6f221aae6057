"""HologramSource (io.source): every format and family of the JPEG Pleno database, on files
written by independent writers (hdf5storage for v7.3, scipy for v5/v7, Pillow for BMP,
numpy for .npy/.npz), with the families' own variable names and NRSH's loader rules."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
from PIL import Image
from tests.io.mat_cases import MAT_CASES, cfield, mat_value, save73

from hol2lfd_qt.errors import HologramFileError, ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.source import open_source


@pytest.mark.parametrize("writer,fname,variables,variable,family", MAT_CASES)
def test_mat_families_by_their_variable_names(tmp_path, writer, fname, variables, variable, family):
    data = {k: mat_value(v) for k, v in variables.items()}
    p = tmp_path / fname
    if writer == "73":
        save73(p, data)
    else:
        scipy.io.savemat(p, data, do_compression=True)
    src = open_source(p)
    assert (src.variable, src.family) == (variable, family)
    assert src.format == ("mat-v7.3" if writer == "73" else "mat-v5")
    holo = src.load()
    expected = data[variable] if "." not in variable else data["CGH"]["Hol"]
    if expected.ndim == 2:
        expected = expected[:, :, None]
    assert holo.family == family and holo.shape == expected.shape[:2]
    if expected.dtype == np.bool_:
        assert holo.kind == "binary" and np.array_equal(holo.field, expected)
    elif np.iscomplexobj(expected):
        assert holo.kind == "complex"
        assert np.array_equal(holo.field, expected.astype(np.complex64))
    else:
        assert holo.kind == "real" and holo.dtype == np.float64
        assert np.array_equal(holo.field, expected)


def test_file_sampling_is_used_and_checked_against_the_config(tmp_path):
    p = tmp_path / "CGH.mat"
    save73(p, {"CGH": mat_value("cgh")})
    src = open_source(p)
    d = src.describe()
    assert d["pitch_m"] == [1e-6, 1e-6] and d["wavelengths_m"] == [633e-9, 532e-9, 460e-9]
    assert src.load().pitch == (1e-6, 1e-6)
    assert src.load().wavelengths == (633e-9, 532e-9, 460e-9)
    good = NRSHConfig(wlen=(633e-9, 532e-9, 460e-9), pixel_pitch=(1e-6, 1e-6), name="ok")
    assert src.load(good).pitch == (1e-6, 1e-6)
    bad = NRSHConfig(wlen=(633e-9, 532e-9, 460e-9), pixel_pitch=(2e-6, 2e-6), name="biplane")
    with pytest.raises(HologramFileError) as exc:
        src.load(bad)
    msg = str(exc.value)
    assert "\n" not in msg and str(p) in msg and "biplane" in msg
    assert "[1e-06, 1e-06]" in msg and "[2e-06, 2e-06]" in msg
    wl = NRSHConfig(wlen=(640e-9, 532e-9, 473e-9), pixel_pitch=(1e-6, 1e-6), name="bcom")
    with pytest.raises(HologramFileError, match="wavelengths .*6.33e-07.* differ .*6.4e-07"):
        src.load(wl)


def test_more_channels_than_wavelengths_keeps_the_first(tmp_path):
    """The CTC's Piano16KR: the red channel of an RGB file."""
    p = tmp_path / "piano.mat"
    f = cfield((6, 8, 3))
    save73(p, {"data": f})
    holo = open_source(p).load(NRSHConfig(wlen=(640e-9,), pixel_pitch=(0.4e-6, 0.4e-6)))
    assert holo.channels == 1 and np.array_equal(
        holo.field[:, :, 0], f[:, :, 0].astype(np.complex64)
    )


def test_explicit_variable_and_family(tmp_path):
    p = tmp_path / "two.mat"
    scipy.io.savemat(p, {"A": cfield((4, 4)), "B": cfield((5, 5), 1)})
    with pytest.raises(HologramFileError, match="2 candidate arrays .*--variable"):
        open_source(p)
    src = open_source(p, variable="B", family="interfere")
    assert src.variable == "B" and src.family == "interfere" and src.shape == (5, 5, 1)
    with pytest.raises(ParameterError, match="unknown family 'bogus'"):
        open_source(p, variable="B", family="bogus")
    with pytest.raises(HologramFileError, match="no array variable 'C' \\(has A, B\\)"):
        open_source(p, variable="C")


def test_npy_and_npz(tmp_path):
    f = cfield((6, 7, 3)).astype(np.complex64)
    np.save(tmp_path / "h.npy", f)
    src = open_source(tmp_path / "h.npy")
    assert src.format == "npy" and src.shape == (6, 7, 3) and src.kind == "complex"
    assert np.array_equal(src.load().field, f)
    np.savez(tmp_path / "z.npz", Hbin=f.real > 0, other=np.zeros(3))
    src = open_source(tmp_path / "z.npz")
    assert src.variable == "Hbin" and src.kind == "binary"
    assert np.array_equal(src.load().field, f.real > 0)
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object))
    with pytest.raises(
        HologramFileError, match=r"obj.npy: not a readable .npy file \(holds Python objects"
    ):
        open_source(tmp_path / "obj.npy")


def _bmp(path, arr, palette=False):
    im = Image.fromarray(arr)
    if palette:
        im = im.convert("P")
    im.save(path, format="BMP")


def test_bcom8_ampli_phase_pair(tmp_path):
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, size=(6, 9, 3), dtype=np.uint8)
    ph = rng.integers(0, 256, size=(6, 9, 3), dtype=np.uint8)
    _bmp(tmp_path / "dices_ampli.bmp", a)
    _bmp(tmp_path / "dices_phase.bmp", ph)
    src = open_source(tmp_path / "dices_phase.bmp")  # either file of the pair
    assert (src.format, src.family, src.shape, src.name) == (
        "bmp-bcom8",
        "bcom8",
        (6, 9, 3),
        "dices",
    )
    holo = src.load()
    expected = (a / 255) * np.exp(1j * 2 * np.pi * ph.astype(float) / 255)
    assert np.allclose(holo.field, expected, atol=1e-6)
    assert abs(holo.field[0, 0, 0]) == pytest.approx(a[0, 0, 0] / 255, abs=1e-6)


def test_wut_display_rgb_set_and_mono(tmp_path):
    rng = np.random.default_rng(2)
    planes = {c: rng.integers(0, 256, size=(5, 8), dtype=np.uint8) for c in "RGB"}
    for c, arr in planes.items():
        _bmp(tmp_path / f"doll_{c}.bmp", arr, palette=(c == "G"))
    src = open_source(tmp_path / "doll_G.bmp")
    assert (src.format, src.family, src.kind, src.shape) == (
        "bmp-wut",
        "wut_disp",
        "real",
        (5, 8, 3),
    )
    holo = src.load()
    assert holo.kind == "real" and holo.dtype == np.float64
    for i, c in enumerate("RGB"):
        assert np.array_equal(holo.field[:, :, i], planes[c].astype(float))
    mono = tmp_path / "mono" / "mermaid.bmp"
    mono.parent.mkdir()
    _bmp(mono, planes["R"])
    h1 = open_source(mono.parent).load()  # a folder holding one file
    assert h1.channels == 1 and np.array_equal(h1.field[:, :, 0], planes["R"].astype(float))
    (tmp_path / "doll_B.bmp").unlink()
    with pytest.raises(HologramFileError, match="doll_B.bmp is missing"):
        open_source(tmp_path / "doll_R.bmp")


def test_exr_pair_either_file(tmp_path):
    f = cfield((8, 6, 3)).astype(np.complex64)
    write_pair(
        Hologram(field=f, pitch=1e-6, wavelengths=(6.4e-7, 5.32e-7, 4.73e-7)), tmp_path, name="x"
    )
    for p in ("x_real.exr", "x_imag.exr"):
        src = open_source(tmp_path / p)
        assert (src.format, src.family, src.name, src.shape) == (
            "exr-pair",
            "bcom32",
            "x",
            (8, 6, 3),
        )
    assert np.array_equal(open_source(tmp_path).load().field, f)


def test_describe_is_the_dataset_card(tmp_path):
    p = tmp_path / "Astronaut_Hol_v2.mat"
    save73(p, {"u1": cfield((6, 8)), "pitch": np.array(2.2e-6), "lambda": np.array(632.8e-9)})
    d = open_source(p).describe()
    assert d == {
        "name": "Astronaut_Hol_v2",
        "family": "emergimg",
        "format": "mat-v7.3",
        "variable": "u1",
        "height": 6,
        "width": 8,
        "channels": 1,
        "kind": "complex",
        "pitch_m": [2.2e-6],
        "wavelengths_m": [632.8e-9],
        "variables": ["lambda", "pitch", "u1"],
        "files": [str(p)],
    }
    assert open_source(p).load().pitch == (2.2e-6, 2.2e-6)


def test_unsupported_and_missing(tmp_path):
    with pytest.raises(HologramFileError, match="nothere.mat: file not found"):
        open_source(tmp_path / "nothere.mat")
    (tmp_path / "a.tif").write_bytes(b"x")
    with pytest.raises(HologramFileError, match="a.tif: unsupported file type"):
        open_source(tmp_path / "a.tif")


def test_hologram_kinds():
    f = np.arange(6.0).reshape(2, 3)
    r = Hologram(field=f, pitch=1e-6, wavelengths=(5e-7,), kind="real", family="wut_disp")
    assert r.dtype == np.float64 and r.family == "wut_disp"
    c = r.as_complex()
    assert c.kind == "complex" and c.dtype == np.complex64 and c.family == "wut_disp"
    assert np.array_equal(c.field[:, :, 0], f.astype(np.complex64))
    b = Hologram(field=f > 2, pitch=1e-6, wavelengths=(5e-7,), kind="binary")
    assert b.dtype == np.bool_ and b.as_complex().field[:, :, 0].tolist() == [[0, 0, 0], [1, 1, 1]]
    assert Hologram(field=f, pitch=1e-6, wavelengths=(5e-7,)).dtype == np.complex64
    with pytest.raises(ValueError, match="kind"):
        Hologram(field=f, pitch=1e-6, wavelengths=(5e-7,), kind="phase")
    with pytest.raises(ValueError, match="cannot hold complex"):
        Hologram(field=f + 1j, pitch=1e-6, wavelengths=(5e-7,), kind="real")


def test_damaged_npy_says_what_is_wrong(tmp_path):
    f = cfield((6, 7)).astype(np.complex64)
    p = tmp_path / "h.npy"
    np.save(p, f)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) - 10])
    with pytest.raises(
        HologramFileError,
        match=r"h.npy: not a readable .npy file \(truncated: the header announces",
    ):
        open_source(p)
    p.write_bytes(b"\x93NUMPY\x01\x00" + data[8:20] + b"{{{" + data[23:])
    with pytest.raises(
        HologramFileError, match=r"h.npy: not a readable .npy file \(damaged .npy header"
    ):
        open_source(p)
    p.write_bytes(b"PK" + data[2:])
    with pytest.raises(
        HologramFileError,
        match=r"h.npy: not a readable .npy file \(not a .npy file: it starts with",
    ):
        open_source(p)


def test_open_dropped_files(tmp_path):
    """What the Input page hands over: one file, a pair in either order, a WUT set."""
    from hol2lfd_qt.app.sources import describe_lines, open_dropped

    f = cfield((8, 6, 3)).astype(np.complex64)
    r, i = write_pair(
        Hologram(field=f, pitch=1e-6, wavelengths=(6.4e-7, 5.32e-7, 4.73e-7)), tmp_path, name="x"
    )
    assert open_dropped([i, r]).paths == (r, i)
    rgb = []
    for c in "RGB":
        rgb.append(tmp_path / f"w_{c}.bmp")
        _bmp(rgb[-1], np.full((4, 5), 7, np.uint8))
    src = open_dropped(rgb[::-1])
    assert src.format == "bmp-wut" and src.paths == tuple(rgb)
    assert describe_lines(src.describe())[0] == "  family       wut_disp"
    with pytest.raises(HologramFileError, match="three files must be one WUT"):
        open_dropped([r, i, rgb[0]])
    with pytest.raises(HologramFileError, match="expected 1 to 3 files"):
        open_dropped([])
