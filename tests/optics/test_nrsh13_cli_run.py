"""``hol2lfd nrsh-run``: NRSH 13's usage modes from the CLI (paired lists, the complex
field as .mat with direction, the dynamic video), a WUT display hologram (mono BMP, family
wut_disp) through the DC and twin filters, and one-line errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from scipy.io import loadmat

from hol2lfd_qt.cli import main
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.optics.kernels import dc_filter, wut
from hol2lfd_qt.optics.kernels import fresnel as fres
from hol2lfd_qt.optics.kernels import propagation as prop
from hol2lfd_qt.optics.kernels.postprocess import quantise

N, P, LAM = 64, 1e-6, 532e-9


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    rng = np.random.default_rng(2)
    f = (rng.standard_normal((N, N, 1)) + 1j * rng.standard_normal((N, N, 1))).astype(np.complex64)
    holo = Hologram(f, (P, P), (LAM,), name="rnd")
    real, _ = write_pair(holo, d, name="rnd")
    cfg = d / "rnd_000.txt"
    save_config(NRSHConfig(wlen=(LAM,), pixel_pitch=(P,), bit_depth=16), cfg)
    return holo, ["--hologram", str(real), "--config", str(cfg)]


def test_individual_mode_pairs_the_lists(pair, tmp_path, capsys):
    _, args = pair
    rc = main(["nrsh-run", *args, "--distance", "1e-4", "2e-4", "--h-pos", "0", "1",
               "--usage-mode", "individual", "-o", str(tmp_path)])  # fmt: skip
    assert rc == 0
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == ["rnd_000_0_0_0_0.0001.png", "rnd_000_1_0_0_0.0002.png"]


def test_complex_mode_saves_the_field_both_directions(pair, tmp_path):
    holo, args = pair
    rc = main(["nrsh-run", *args, "--distance", "1e-4", "--usage-mode", "complex",
               "-o", str(tmp_path)])  # fmt: skip
    assert rc == 0
    u = loadmat(tmp_path / "rnd_000_0.0001.mat")["u"]
    ref = prop.asm(holo.channel(0), pitch=(P, P), wavelength_m=LAM, distance_m=1e-4)
    np.testing.assert_allclose(u, ref, atol=1e-5)
    rc = main(["nrsh-run", *args, "--distance", "1e-4", "--usage-mode", "complex",
               "--direction", "inverse", "-o", str(tmp_path / "inv")])  # fmt: skip
    inv = loadmat(tmp_path / "inv" / "rnd_000_0.0001.mat")["u"]
    back = prop.asm(holo.channel(0), pitch=(P, P), wavelength_m=LAM, distance_m=-1e-4)
    assert rc == 0
    np.testing.assert_allclose(inv, back, atol=1e-5)


def test_dynamic_mode_writes_the_mp4(pair, tmp_path):
    _, args = pair
    rc = main(["nrsh-run", *args, "--distance", "1e-4", "2e-4", "--usage-mode", "dynamic",
               "--fps", "4", "--name-prefix", "p_", "-o", str(tmp_path)])  # fmt: skip
    assert rc == 0
    assert (tmp_path / "p_rnd_000_nFrames2_at4FPS.mp4").stat().st_size > 0
    assert (tmp_path / "p__VideoLog.txt").exists() and not list(tmp_path.glob("*.png"))


def test_mismatched_lists_are_one_line(pair, tmp_path, capsys):
    _, args = pair
    rc = main(["nrsh-run", *args, "--distance", "1e-4", "2e-4", "3e-4", "--h-pos", "0", "1",
               "--usage-mode", "individual", "-o", str(tmp_path)])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and "mismatch in parameter list lengths, wrt. h_pos" in err
    assert len(err.strip().splitlines()) == 1 and not list(tmp_path.glob("*.png"))


def test_wut_display_bmp_with_the_family(tmp_path):
    rng = np.random.default_rng(9)
    raw = (rng.random((32, 48)) * 255).astype(np.uint8)
    bmp = tmp_path / "mermaid.bmp"
    Image.fromarray(raw, mode="L").save(bmp)
    cfg = tmp_path / "mermaid_000.txt"
    cfg.write_text(
        "wlen : 632.8e-9\npixel_pitch : 3.45e-6\nmethod : Fourier-Fresnel\n"
        "ref_wave_rad : 0.350\nperc_clip : 1\nperc_value :\nhist_stretch : 1\nbit_depth : 8\n"
        "dc_filter_type : wut\ndc_filter_size : 0.1\nimg_flt : R\noffaxisfilter : v\n"
    )
    out = tmp_path / "out"
    rc = main(["nrsh-run", "--hologram", str(bmp), "--config", str(cfg), "--family",
               "wut_disp", "--distance", "0.3", "-o", str(out)])  # fmt: skip
    assert rc == 0
    got = read_png(out / "mermaid_000_0_0_0_0.3.png").astype(np.int64)
    u = fres.fourier_fresnel(raw.astype(np.complex64), pitch=(3.45e-6, 3.45e-6),
                             wavelength_m=632.8e-9, distance_m=0.3, ref_wave_rad=0.35)  # fmt: skip
    a = wut.twin_filter(np.abs(dc_filter.apply_dc_filter(u.astype(np.complex128), "wut", 0.1)), "R")
    expect = quantise(a.astype(np.float32), 8).astype(np.int64)
    assert got.shape == expect.shape == (32, 24)
    assert np.mean(np.abs(got - expect) <= 2) >= 0.99


def test_nrsh_table_of_a_preset_is_checked_and_runs(pair, tmp_path):
    """A preset's [nrsh] table (TOML, as presets and job files carry it) → RunOptions."""
    import tomllib

    from hol2lfd_qt.app.nrsh13 import check_nrsh_table, nrsh_run, options_from
    from hol2lfd_qt.errors import PresetError
    from hol2lfd_qt.io.nrsh_config import load_config

    doc = tomllib.loads(
        '[nrsh]\nusagemode = "individual"\nclip_min = [0.5, 0.2]\nclip_max = [2.0, 3.0]\n'
        'use_first_frame_reference = false\nresize_fun = "dr"\nname_prefix = "p_"\n'
    )
    values = check_nrsh_table(doc["nrsh"], path="x.toml")
    opts = options_from(values)
    assert (opts.usagemode, opts.clip_min, opts.resize_fun) == ("individual", (0.5, 0.2), "DR")
    holo, args = pair
    cfg = load_config(args[3])
    res = nrsh_run(holo, cfg, distances=[1e-3, 2e-3], apertures=[(32, 32)], options=opts,
                   out_dir=tmp_path)  # fmt: skip
    assert [p.name for p in res.paths] == [
        "p_rnd_000_0_0_[32x32]_0.001_LR.png",
        "p_rnd_000_0_0_[32x32]_0.002_LR.png",
    ]
    assert res.clip_min == [0.5, 0.2]
    with pytest.raises(PresetError, match=r"x.toml.*nrsh.usagemode.*expected one of"):
        check_nrsh_table({"usagemode": "sweep"}, path="x.toml")
    with pytest.raises(PresetError, match=r"nrsh.clip_max"):
        check_nrsh_table({"clip_max": "high"}, path="x.toml")
    with pytest.raises(PresetError, match="cues"):
        check_nrsh_table({"cues": 1}, path="x.toml")


def test_binary_mat_hologram_is_prefiltered(tmp_path):
    """A logical ``Hbin`` .mat (scipy as the independent writer): the reader's kind and
    family (bcom32_bin) switch on NRSH's pre-filter; the PNG is the filtered field's view."""
    from scipy.io import savemat

    from hol2lfd_qt.optics.kernels import binary

    bits = np.random.default_rng(4).random((32, 24)) > 0.5
    savemat(tmp_path / "dices_bin.mat", {"Hbin": bits})
    cfg = tmp_path / "dices_bin_000.txt"
    cfg.write_text(
        "wlen : 532e-9\npixel_pitch : 1e-6\nmethod : ASM\nbit_depth : 16\noffaxisfilter : h\n"
    )
    out = tmp_path / "out"
    rc = main(["nrsh-run", "--hologram", str(tmp_path / "dices_bin.mat"), "--config", str(cfg),
               "--distance", "1e-4", "-o", str(out)])  # fmt: skip
    assert rc == 0
    got = read_png(out / "dices_bin_000_0_0_0_0.0001.png").astype(np.int64)
    f = binary.prefilter(bits, offaxisfilter="h")
    a = np.abs(prop.asm(f, pitch=(P, P), wavelength_m=LAM, distance_m=1e-4))
    expect = quantise(a.astype(np.float32), 16).astype(np.int64)
    assert got.shape == expect.shape == (16, 24)
    assert np.mean(np.abs(got - expect) <= 2) >= 0.99


def test_binary_mat_with_a_bad_offaxisfilter_is_one_line(tmp_path, capsys):
    from scipy.io import savemat

    savemat(tmp_path / "h.mat", {"Hbin": np.zeros((8, 8), bool)})
    cfg = tmp_path / "h_000.txt"
    cfg.write_text("wlen : 532e-9\npixel_pitch : 1e-6\nmethod : ASM\noffaxisfilter : x\n")
    rc = main(["nrsh-run", "--hologram", str(tmp_path / "h.mat"), "--config", str(cfg),
               "--distance", "1e-4", "-o", str(tmp_path / "o")])  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "expected offaxisfilter to be one of the following char. array" in err
    assert len(err.splitlines()) == 1 and not (tmp_path / "o").exists()


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(
    st.sampled_from(["usagemode", "direction", "fps", "name_prefix", "clip_min", "clip_max",
                     "resize_fun", "target_res", "family", "use_first_frame_reference", "x"]),
    st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
              st.text(max_size=8), st.lists(st.floats(-2, 5), max_size=3)),
    max_size=5,
))  # fmt: skip
def test_fuzz_nrsh_table_gives_values_or_one_preset_error(table):
    from hol2lfd_qt.app.nrsh13 import check_nrsh_table, options_from
    from hol2lfd_qt.errors import PresetError

    try:
        values = check_nrsh_table(table, path="f.toml")
    except PresetError as err:
        assert "\n" not in str(err) and "f.toml" in str(err)
        return
    fam = values.pop("family", "")
    options_from(values, family=fam)
