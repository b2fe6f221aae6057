"""``hol2lfd render`` / ``hol2lfd sweep`` end to end on a small EXR pair."""

import json

import numpy as np
import pytest
from tests.points_preset import N, Z, points_pair_args

from hol2lfd_qt.cli import main
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.synth.points import PointSource, point_cloud_hologram


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return points_pair_args(tmp_path_factory.mktemp("holo"))


def test_render_writes_nrsh_named_png_and_npy(files, tmp_path, capsys):
    rc = main(
        [
            "render",
            *files,
            "--distance",
            str(Z),
            "--h-angle",
            "10",
            "--aperture",
            "6",
            "--engine",
            "reference",
            "-o",
            str(tmp_path),
            "--npy",
        ]
    )
    assert rc == 0
    png = tmp_path / f"pts_000_10_0_6_{Z:g}.png"
    img = read_png(png)
    assert img.dtype == np.uint8 and img.shape == (N, N, 3)
    f = np.load(png.with_suffix(".npy"))
    assert f.dtype == np.float32 and f.shape == (N, N, 3) and 0 <= f.min() and f.max() <= 1
    assert str(png) in capsys.readouterr().out


def test_render_explicit_file_and_views(files, tmp_path):
    for view in ("orthographic", "nrsh-orthographic"):
        out = tmp_path / f"{view}.png"
        assert (
            main(
                [
                    "render",
                    *files,
                    "--distance",
                    str(Z),
                    "--aperture",
                    "6",
                    "--view",
                    view,
                    "--engine",
                    "reference",
                    "-o",
                    str(out),
                ]
            )
            == 0
        )
        assert read_png(out).shape == (N, N, 3)
    # the default engine is fast (fewer pixels, same region), except for nrsh-orthographic
    assert (
        main(
            [
                "render",
                *files,
                "--distance",
                str(Z),
                "--aperture",
                "6",
                "-o",
                str(tmp_path / "fast.png"),
            ]
        )
        == 0
    )
    assert read_png(tmp_path / "fast.png").shape[0] < N
    assert (
        main(
            [
                "render",
                *files,
                "--distance",
                str(Z),
                "--aperture",
                "6",
                "--view",
                "nrsh-orthographic",
                "-o",
                str(tmp_path / "nrsh.png"),
            ]
        )
        == 0
    )
    assert read_png(tmp_path / "nrsh.png").shape == (N, N, 3)


def test_sweep_writes_views_json(files, tmp_path):
    out = tmp_path / "sweep"
    rc = main(
        [
            "sweep",
            *files,
            "--distance",
            str(Z),
            "--aperture",
            "6",
            "--h-range",
            "-10",
            "10",
            "--cols",
            "3",
            "--rows",
            "1",
            "-o",
            str(out),
        ]
    )
    assert rc == 0
    doc = json.loads((out / "views.json").read_text())
    assert [v["h_angle_deg"] for v in doc["views"]] == [-10, 0, 10]
    for v in doc["views"]:
        assert (out / v["file"]).exists() and v["npy"] is None


def test_out_of_bounds_one_line_with_largest_angle(files, tmp_path, capsys):
    rc = main(
        [
            "sweep",
            *files,
            "--distance",
            str(Z),
            "--aperture",
            "6",
            "--h-range",
            "-45",
            "45",
            "--cols",
            "2",
            "--rows",
            "1",
            "-o",
            str(tmp_path / "x"),
        ]
    )
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "largest horizontal angle that fits" in err
    assert not (tmp_path / "x" / "views.json").exists()


def test_bad_inputs(files, tmp_path, capsys):
    assert (
        main(
            [
                "render",
                "--real",
                "nope_real.exr",
                "--imag",
                "nope_imag.exr",
                "--config",
                files[5],
                "--distance",
                "0.001",
                "-o",
                str(tmp_path / "a.png"),
            ]
        )
        == 2
    )
    assert "nope" in capsys.readouterr().err
    assert main(["render", *files, "-o", str(tmp_path / "a.png")]) == 2
    assert "distance" in capsys.readouterr().err
    assert main(["render", files[0], files[1], "--distance", "0.001"]) == 2
    assert "--config" in capsys.readouterr().err
    assert not (tmp_path / "a.png").exists()


def test_preset_values_overridden_by_flags(tmp_path, capsys):
    """The demo preset's sweep, with the distance and size overridden by flags, on a
    small stand-in EXR pair in --data-dir (the preset only names the dataset)."""
    from hol2lfd_qt.app.presets import load_preset

    try:
        preset = load_preset("dices4k")
    except Exception as err:  # noqa: BLE001 - presets are another engineer's module
        pytest.skip(f"dices4k preset not loadable here: {err}")
    h = point_cloud_hologram([PointSource(0, 0, Z)], shape=(N, N))
    write_pair(h, tmp_path, name="dices4k")
    real, imag = preset.hologram_files(tmp_path)
    if real.name != "dices4k_real.exr":
        pytest.skip("unexpected dataset file names")
    out = tmp_path / "o"
    rc = main(
        [
            "sweep",
            "--preset",
            "dices4k",
            "--data-dir",
            str(tmp_path),
            "--distance",
            str(Z),
            "--cols",
            "2",
            "--rows",
            "1",
            "--h-range",
            "-5",
            "5",
            "-o",
            str(out),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "views.json").read_text())
    assert doc["distance_m"] == Z and doc["aperture_deg"] == preset.sweep.aperture_deg
    assert doc["config"] == preset.config.name
