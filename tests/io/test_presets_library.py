"""The shipped preset library: every preset validates, states its sources and unknowns,
its sweep fits its hologram; malformed presets name the field; dataset checks."""

from __future__ import annotations

import json
import math
import re
import tomllib

import numpy as np
import pytest

from hol2lfd_qt.app.presets import (
    UNKNOWN,
    check_dataset,
    list_presets,
    load_preset,
    preset_from_dict,
    save_preset,
    sha256_file,
)
from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import PresetError
from hol2lfd_qt.paths import presets_dir
from hol2lfd_qt.progress import drive

SHIPPED = list_presets()
#: The b<>com EXR-pair presets (the CTC presets read .mat files: tests/io/test_source_presets.py)
BCOM = [p for p in SHIPPED if "real" in tomllib.loads(p.read_text())["dataset"]]

#: NRSH_PORT.md "BCOM data": pitch (µm) and the JPEG Pleno test distances (mm) as listed
#: there (a transcription check of the presets against the document they cite).
BCOM_TABLE = {
    "dices4k": (0.4, [1.64, 2.5, 3.275]),
    "dices8k": (0.4, [3.28, 5, 6.55]),
    "dices16k": (0.4, [6.56, 10, 13.1]),
    "deepdices2k": (4.8, [5.07, 246]),
    "deepdices8k4k": (4.8, [10.1, 492]),
    "deepdices16k": (0.4, [3.38, 45.9]),
    "ballet8k4k": (4.8, [5.84, 51.9]),
    "breakdancers8k4k": (4.8, [0, 25, 81]),
    "piano16k": (0.4, [6.8, 10, 12.5]),
    "specularcar16k": (0.4, [4.4, 5, 10]),
    "ring16k": (0.4, [6, 8, 10]),
    "biplane16k": (1.0, [37.4, 45.5, 49.7]),
}
#: Resolution from the names (NRSH_PORT.md: "resolution from the names").
NAME_SIZES = {"2k": 2048, "4k": 4096, "8k": 8192, "16k": 16384}


def test_library_covers_the_bcom_table():
    assert {p.stem for p in BCOM} == set(BCOM_TABLE)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_preset_loads_and_validates(path, tmp_path):
    pr = load_preset(path)
    assert pr.name == path.stem
    assert pr.dataset.parameters_source not in ("", UNKNOWN)
    assert pr.dataset.url not in ("", UNKNOWN)
    assert pr.layout().n_views == pr.sweep.n_views  # the quilt layout is valid
    # loading by name from the presets folder gives the same preset
    assert load_preset(path.stem) == pr
    # round trip through TOML keeps every field, the new list fields included
    # (config reference made absolute so the copy can live elsewhere)
    copy = pr.replace(config_file=str((path.parent / pr.config_file).resolve()))
    back = load_preset(save_preset(copy, tmp_path / f"{pr.name}.toml"))
    assert back.replace(config_file=pr.config_file) == pr


@pytest.mark.parametrize("path", BCOM, ids=lambda p: p.stem)
def test_bcom_presets_match_the_published_parameters(path):
    pr = load_preset(path)
    pitch_um, dists_mm = BCOM_TABLE[pr.name]
    assert pr.config.pixel_pitch == pytest.approx((pitch_um * 1e-6,) * 2)
    assert pr.config.wlen == pytest.approx((640e-9, 532e-9, 473e-9))
    assert pr.config.method == "asm"
    assert pr.dataset.test_distances_m == pytest.approx([d * 1e-3 for d in dists_mm])
    if pr.name != "dices4k":  # dices4k: the thesis z = 1.7 mm; the others a test distance
        assert any(pr.sweep.distance_m == pytest.approx(d * 1e-3) for d in dists_mm)
    else:
        assert (
            pr.sweep.distance_m,
            pr.sweep.h_range_deg,
            pr.sweep.cols,
            pr.sweep.rows,
            pr.sweep.aperture_deg,
        ) == (0.0017, (-20.0, 20.0), 8, 6, 6.0)
    m = re.search(r"(\d+)k(\d+k)?$", pr.name)
    if m.group(2):  # 8K4K: which side is which is not established -> unknown
        assert (pr.dataset.width, pr.dataset.height) == (UNKNOWN, UNKNOWN)
    else:
        n = NAME_SIZES[m.group(1) + "k"]
        assert (pr.dataset.width, pr.dataset.height) == (n, n)


@pytest.mark.parametrize("path", BCOM, ids=lambda p: p.stem)
def test_unknowns_are_declared_not_invented(path):
    """Every "unknown" value is listed in dataset.unknown; a config key listed as unknown
    is not set in the NRSH .txt (the preset's choice lives in the preset, stated)."""
    pr = load_preset(path)
    raw = tomllib.loads(path.read_text())
    for k, v in raw["dataset"].items():
        if v == UNKNOWN:
            assert f"dataset.{k}" in pr.dataset.unknown, k
    cfg_file = (path.parent / raw["config"]["file"]).resolve()
    active = {
        line.split(":", 1)[0].strip().lower()
        for line in cfg_file.read_text().splitlines()
        if line.strip() and not line.lstrip().startswith("#")
    }
    for u in pr.dataset.unknown:
        if u.startswith("config."):
            key = u.split(".", 1)[1]
            assert key not in active, f"{cfg_file.name} sets {key}, listed unknown"
            assert key in pr.dataset.notes  # and the preset says what it uses instead


def _diffraction_half_angle_deg(wavelength_m, pitch_m):
    return math.degrees(math.asin(wavelength_m / (2 * pitch_m)))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_sweep_fits_the_hologram_and_its_diffraction_cone(path):
    """Every view's aperture lies inside the hologram (NRSH index rules), and the widest
    view direction plus the aperture stays within the blue channel's diffraction cone
    asin(λ/2p), outside of which the hologram holds no light."""
    from hol2lfd_qt.optics.kernels.aperture import aperture_window

    pr = load_preset(path)
    ds = pr.dataset
    if ds.synthetic:
        shape = (ds.size, ds.size)
    elif ds.width == UNKNOWN:
        shape = (4096, 4096)  # 8K x 4K in an unknown orientation: the smaller side both ways
    else:
        shape = (ds.height, ds.width)
    sw = pr.sweep
    for h, v in sw.angles_deg():
        win = aperture_window(
            shape,
            pr.config.pixel_pitch,
            distance_m=sw.distance_m,
            h_angle_deg=h,
            v_angle_deg=v,
            aperture_deg=sw.aperture_deg,
        )
        assert win is not None and win.valid, (h, win)
    cone = _diffraction_half_angle_deg(min(pr.config.wlen), pr.config.pixel_pitch[0])
    assert max(abs(a) for a in sw.h_range_deg) + sw.aperture_deg <= cone


@pytest.mark.parametrize("path", BCOM, ids=lambda p: p.stem)
def test_derived_angles_follow_the_stated_rule(path):
    """Angles not published for a hologram are the thesis angles scaled by its diffraction
    cone relative to dices4k's, as parameters_source says."""
    pr = load_preset(path)
    a0 = _diffraction_half_angle_deg(473e-9, 0.4e-6)
    a = _diffraction_half_angle_deg(473e-9, pr.config.pixel_pitch[0])
    assert pr.sweep.h_range_deg[1] == pytest.approx(20 * a / a0, abs=0.006)
    assert pr.sweep.aperture_deg == pytest.approx(6 * a / a0, abs=0.006)
    if pr.name != "dices4k":
        assert "Hol2LFD choice" in pr.dataset.parameters_source


def _base() -> dict:
    data = tomllib.loads((presets_dir() / "dices8k.toml").read_text())
    data["config"]["file"] = str((presets_dir() / data["config"]["file"]).resolve())
    return data


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda d: d["dataset"].update(test_distances_m="far"), "dataset.test_distances_m"),
        (lambda d: d["dataset"].update(test_distances_m=[-1.0]), "dataset.test_distances_m"),
        (lambda d: d["dataset"].update(unknown=[3]), "dataset.unknown"),
        (lambda d: d["dataset"].update(unknown="config.apod"), "dataset.unknown"),
        (lambda d: d["dataset"].update(sha256_real="abc"), "dataset.sha256_real"),
        (lambda d: d["dataset"].update(width="wide"), "dataset.width"),
        (lambda d: d["quilt"].update(width=3361), "quilt.width"),
        (lambda d: d["quilt"].update(height=3362), "quilt.height"),
        (lambda d: d["sweep"].update(cols=0), "sweep.cols"),
        (lambda d: d["sweep"].update(h_range_deg=[-95.0, 20.0]), "sweep.h_range_deg"),
        (lambda d: d["config"].update(perc_value=200), "config"),
        (lambda d: d.update(colours="rgb"), "colours"),
    ],
)
def test_malformed_preset_names_the_field(mutate, field):
    data = _base()
    mutate(data)
    with pytest.raises(PresetError) as exc:
        preset_from_dict(data, path="bad.toml")
    assert exc.value.field == field
    assert f"'{field}'" in str(exc.value) and "bad.toml" in str(exc.value)


# -- dataset check ------------------------------------------------------------------------


@pytest.fixture
def small_preset(tmp_path):
    """A dices8k-like preset for a 64x32 synthetic pair written in tmp_path/data."""
    from hol2lfd_qt.io.exr import write_pair
    from hol2lfd_qt.synth import PointSource, point_cloud_hologram

    holo = point_cloud_hologram([PointSource(0, 0, 2e-5)], shape=(32, 64))
    real, imag = write_pair(holo, tmp_path / "data", name="dices8k")
    data = _base()
    data["dataset"].update(
        width=64,
        height=32,
        sha256_real=sha256_file(real),
        sha256_imag=sha256_file(imag),
        bytes_real=real.stat().st_size,
    )
    path = tmp_path / "small.toml"
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    return load_preset(path), tmp_path / "data"


def _by_item(checks):
    return {c.item: c for c in checks}


def test_check_dataset_accepts_matching_files(small_preset):
    pr, data = small_preset
    checks = _by_item(drive(check_dataset(pr, data)))
    for item in (
        "real.exists",
        "imag.exists",
        "pair.exr",
        "pair.width",
        "pair.height",
        "pair.channels",
        "real.bytes",
        "real.sha256",
        "imag.sha256",
    ):
        assert checks[item].ok is True, checks[item]
    assert checks["imag.bytes"].ok is None  # the preset does not know it


def test_check_dataset_reports_mismatch_and_missing(small_preset):
    pr, data = small_preset
    ds = pr.dataset.__class__(**{**pr.dataset.__dict__, "width": 128, "sha256_imag": "0" * 64})
    checks = _by_item(drive(check_dataset(pr.replace(dataset=ds), data)))
    assert checks["pair.width"].ok is False and "expected 128" in checks["pair.width"].message
    assert checks["imag.sha256"].ok is False
    assert checks["real.sha256"].ok is True
    (data / "dices8k_imag.exr").unlink()
    checks = _by_item(drive(check_dataset(pr, data)))
    assert checks["imag.exists"].ok is False and "pair.exr" not in checks


def test_cli_presets_list_show_check(small_preset, capsys, tmp_path):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    for p in SHIPPED:
        assert re.search(rf"^{p.stem}\s", out, re.M)
    assert main(["presets", "show", "ballet8k4k", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["dataset"]["width"] == UNKNOWN and "config.perc_value" in doc["dataset"]["unknown"]
    assert doc["config_resolved"]["perc_value"] == 97.0
    pr, data = small_preset
    assert main(["presets", "check", str(pr.path), "--data-dir", str(data)]) == 0
    assert main(["presets", "check", "dices4k", "--data-dir", str(tmp_path / "none")]) == 1
    assert "not found" in capsys.readouterr().out
    assert main(["presets", "show", "no-such-preset"]) == 2


def test_8k4k_sizes_are_consistent_with_the_name_either_way():
    """Where the orientation is unknown, a pair of 8192 x 4096 in either orientation is
    what the notes describe (the check cannot fail it on size)."""
    for name in ("ballet8k4k", "breakdancers8k4k", "deepdices8k4k"):
        pr = load_preset(name)
        assert "8192 x 4096" in pr.dataset.notes
        assert {"dataset.width", "dataset.height"} <= set(pr.dataset.unknown)
        assert np.isfinite(pr.sweep.distance_m)
