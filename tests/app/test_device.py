"""The recipe's ``device``: a Looking Glass model sets the quilt layout and the sweep's
view count and view cone unless they are given."""

from __future__ import annotations

import pytest

from hol2lfd_qt.app.devices import device_sweep_defaults
from hol2lfd_qt.app.parse import recipe_from_dict
from hol2lfd_qt.app.presets import load_preset, preset_to_dict
from hol2lfd_qt.errors import PresetError
from hol2lfd_qt.lgp.models import get_model


def test_go_gives_its_default_quilt_views_and_cone():
    r = recipe_from_dict({"preset": "demo", "device": "go"})
    lay = r.layout()
    assert (lay.cols, lay.rows, lay.width, lay.height) == (11, 6, 4092, 4092)
    assert lay.aspect == pytest.approx(0.5625)
    assert (r.sweep.cols, r.sweep.rows) == (11, 6)
    half = get_model("go").view_cone_deg / 2
    assert r.sweep.h_range_deg == (-half, half)
    assert r.device == "go"


def test_display_name_is_stored_as_the_key():
    assert recipe_from_dict({"preset": "demo", "device": "Go"}).device == "go"


def test_given_sweep_keys_win_and_tiles_keep_the_model_size():
    r = recipe_from_dict(
        {"preset": "demo", "device": "go", "sweep": {"cols": 4, "rows": 2, "h_range_deg": [-5, 5]}}
    )
    assert (r.sweep.cols, r.sweep.rows, r.sweep.h_range_deg) == (4, 2, (-5.0, 5.0))
    lay = r.layout()
    assert (lay.tile_width, lay.tile_height) == (372, 682)
    assert lay.aspect == pytest.approx(0.5625)


def test_explicit_quilt_size_wins_over_the_model():
    r = recipe_from_dict(
        {"preset": "demo", "device": "go", "quilt": {"width": 1100, "height": 600}}
    )
    lay = r.layout()
    assert (lay.width, lay.height, lay.cols, lay.rows) == (1100, 600, 11, 6)
    assert lay.aspect == pytest.approx(0.5625)


def test_no_device_keeps_the_portrait_rule_and_the_key():
    plain = load_preset("demo")
    assert plain.device is None
    assert "device" not in plain.parameters()  # keys of earlier manifests unchanged
    assert recipe_from_dict({"preset": "demo", "device": "go"}).key() != plain.key()


def test_device_set_in_a_base_preset_is_inherited(tmp_path):
    import tomli_w

    base = tmp_path / "gopre.toml"
    from hol2lfd_qt.paths import presets_dir

    d = preset_to_dict(load_preset("demo"))
    d["config"]["file"] = str((presets_dir() / d["config"]["file"]).resolve())
    d.update(name="gopre", device="go")
    d["quilt"].pop("width", None), d["quilt"].pop("height", None)
    d["sweep"].update(cols=11, rows=6)
    base.write_text(tomli_w.dumps(d))
    r = recipe_from_dict({"preset": str(base), "name": "j"}, base_dir=tmp_path)
    assert r.device == "go" and r.layout().width == 4092
    assert preset_to_dict(load_preset(base))["device"] == "go"


@pytest.mark.parametrize("bad", ["nope", 5, ["go"], "x" * 5000])
def test_unknown_or_wrong_device_names_the_field(bad):
    with pytest.raises(PresetError, match=r"job\[1\]\.device"):
        recipe_from_dict({"preset": "demo", "device": bad}, where="job[1]")


def test_sweep_defaults_of_none_are_empty():
    assert device_sweep_defaults(None) == {}
    assert device_sweep_defaults("portrait")["cols"] == get_model("portrait").quilt.cols


def test_cli_sweep_device_flag_names_the_flag(capsys):
    from hol2lfd_qt.cli import main

    assert main(["sweep", "--preset", "demo", "--device", "nope", "-o", "x"]) == 2
    err = capsys.readouterr().err
    assert "--device" in err and "unknown Looking Glass model" in err
    assert len(err.strip().splitlines()) == 1


def test_cli_sweep_with_a_device_writes_the_models_quilt(tmp_path):
    from PIL import Image

    from hol2lfd_qt.cli import main
    from hol2lfd_qt.io.exr import write_pair
    from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
    from hol2lfd_qt.synth import PointSource, point_cloud_hologram, scaled_distance

    n, pitch = 128, 0.4e-6
    z = scaled_distance(n)
    holo = point_cloud_hologram([PointSource(0, 0, z)], shape=(n, n), pitch_m=pitch, name="p")
    write_pair(holo, tmp_path, name="p")
    save_config(
        NRSHConfig(wlen=holo.wavelengths, pixel_pitch=(pitch, pitch), name="p_000"),
        tmp_path / "p_000.txt",
    )
    out = tmp_path / "out"
    argv = ["sweep", "--real", str(tmp_path / "p_real.exr"), "--imag"]
    argv += [str(tmp_path / "p_imag.exr"), "--config", str(tmp_path / "p_000.txt")]
    argv += ["--distance", str(z), "--aperture", "2", "--device", "go", "--cols", "2"]
    argv += ["--rows", "1", "--h-range", "-5", "5", "--quilt", "-o", str(out)]
    assert main(argv) == 0
    (quilt,) = out.glob("*_qs2x1a0.5625.png")
    assert Image.open(quilt).size == (2 * 372, 682)
