"""``hol2lfd quilt`` and ``hol2lfd interleave``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from hol2lfd_qt.cli import main
from hol2lfd_qt.io.views import write_views
from hol2lfd_qt.lgp import Calibration
from hol2lfd_qt.quilt import QuiltLayout, load_quilt, native_image, split, virtual_lens_view


def make_views(folder, n, *, with_json):
    folder.mkdir()
    names = []
    for i in range(n):
        view = np.zeros((32, 24, 3), np.uint8)
        view[..., 0] = (10 + 20 * i) % 256
        name = f"view_{i}.png"  # natural order: view_2 before view_10
        Image.fromarray(view).save(folder / name)
        names.append(name)
    if with_json:
        # listed out of order: the index decides
        entries = [
            {"index": i, "file": names[i], "h_angle_deg": -5 + i, "v_angle_deg": 0}
            for i in reversed(range(n))
        ]
        doc = {"format": 1, "cols": 4, "rows": 3, "hologram": {"name": "scene"}}
        doc |= {"distance_m": 0.01, "aperture_deg": 6, "clip": [0.0, 1.0]}
        write_views(folder, {**doc, "views": entries})  # records each file's sha256


@pytest.mark.parametrize("with_json", [True, False])
def test_quilt_command_keeps_view_order(tmp_path, capsys, with_json):
    views = tmp_path / "views"
    make_views(views, 12, with_json=with_json)
    out = tmp_path / "q.png"
    argv = ["quilt", str(views), "--tile", "24x32", "-o", str(out)]
    if not with_json:
        argv += ["--cols", "4", "--rows", "3"]
    assert main(argv) == 0
    quilt, layout, meta = load_quilt(out)
    assert layout == QuiltLayout(4, 3, 96, 96)
    assert [int(t[0, 0, 0]) for t in split(quilt, layout)] == [10 + 20 * i for i in range(12)]
    if with_json:
        assert meta["hologram"] == {"name": "scene"}
        assert meta["angles_deg"][0] == [-5, 0]


def test_quilt_default_name_and_wrong_count(tmp_path, capsys):
    views = tmp_path / "views"
    make_views(views, 12, with_json=True)
    assert main(["quilt", str(views), "--tile", "24x32"]) == 0
    assert (views / "scene_qs4x3a0.75.png").is_file()
    assert main(["quilt", str(views), "--cols", "5", "--rows", "3"]) == 2
    assert "12 views for a 5×3 quilt" in capsys.readouterr().err


def test_interleave_command(tmp_path, capsys):
    layout = QuiltLayout(8, 6, 8 * 21, 6 * 28)
    quilt = np.random.default_rng(2).integers(
        0, 256, (layout.height, layout.width, 3), dtype=np.uint8
    )
    qpath = tmp_path / "s_qs8x6a0.75.png"
    Image.fromarray(quilt).save(qpath)
    cal = Calibration.portrait_mock().replace(screen_w=96, screen_h=128)
    visual = tmp_path / "visual.json"
    visual.write_text(json.dumps(cal.to_visual_json()))
    out = tmp_path / "native.png"
    assert main(["interleave", str(qpath), "--calibration", str(visual), "-o", str(out)]) == 0
    native = native_image(quilt, layout, cal.replace(hwid=""))
    np.testing.assert_array_equal(np.asarray(Image.open(out)), native)
    seen = tmp_path / "seen.png"
    assert (
        main(
            [
                "interleave",
                str(qpath),
                "--calibration",
                str(visual),
                "--view-angle",
                "3",
                "-o",
                str(seen),
            ]
        )
        == 0
    )
    np.testing.assert_array_equal(
        np.asarray(Image.open(seen)), virtual_lens_view(native, cal, 48, 3.0)
    )


def test_interleave_with_mock_calibration_and_bad_calibration(tmp_path, capsys):
    layout = QuiltLayout(8, 6, 8 * 21, 6 * 28)
    quilt = np.full((layout.height, layout.width, 3), 100, np.uint8)  # compresses fast
    qpath = tmp_path / "s_qs8x6a0.75.png"
    Image.fromarray(quilt).save(qpath)
    out = tmp_path / "seen.png"
    assert main(["interleave", str(qpath), "--calibration", "mock", "-o", str(out)]) == 0
    got = np.asarray(Image.open(out))
    assert got.shape == (2048, 1536, 3) and (got == 100).all()
    assert (
        main(
            ["interleave", str(qpath), "--calibration", str(tmp_path / "none.json"), "-o", str(out)]
        )
        == 2
    )
    assert "none.json" in capsys.readouterr().err


def test_quilt_and_interleave_for_a_device(tmp_path, capsys):
    views = tmp_path / "views"
    make_views(views, 66, with_json=False)
    out = tmp_path / "go.png"
    assert main(["quilt", str(views), "--device", "go", "-o", str(out)]) == 0
    quilt, layout, meta = load_quilt(out)
    assert (layout.cols, layout.rows, layout.width, layout.height) == (11, 6, 4092, 4092)
    assert layout.aspect == pytest.approx(0.5625) and meta["device"] == "go"
    # other view counts: the recipe's rule, tiles of the model's tile size at its aspect
    other = tmp_path / "go8x6.png"
    views48 = tmp_path / "views48"
    make_views(views48, 48, with_json=False)
    argv = ["quilt", str(views48), "--device", "go", "--cols", "8", "--rows", "6"]
    assert main([*argv, "-o", str(other)]) == 0
    from hol2lfd_qt.app.devices import device_model

    lay8 = load_quilt(other)[1]
    go = device_model("go").quilt
    assert (lay8.cols, lay8.rows, lay8.tile_width, lay8.tile_height) == (8, 6, 372, 682)
    assert lay8.aspect == pytest.approx(go.aspect)
    native = tmp_path / "native.png"
    assert main(["interleave", str(out), "--device", "go", "-o", str(native)]) == 0
    from hol2lfd_qt.lgp.models import get_model

    cal = get_model("go").calibration
    got = np.asarray(Image.open(native))
    assert got.shape == (2560, 1440, 3)
    np.testing.assert_array_equal(got, native_image(quilt, layout, cal))


def test_a_folder_whose_files_do_not_match_views_json_is_refused(tmp_path, capsys):
    views = tmp_path / "views"
    make_views(views, 12, with_json=True)
    view = np.full((32, 24, 3), 99, np.uint8)
    Image.fromarray(view).save(views / "view_3.png")  # replaced after the sweep
    assert main(["quilt", str(views), "--tile", "24x32"]) == 2
    err = capsys.readouterr().err
    assert "views[8].sha256" in err and "view_3.png does not match" in err  # listed 9th
    assert not list(views.glob("*_qs*"))
