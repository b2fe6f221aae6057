"""``hol2lfd sweep --png-compression`` and ``--timings``, and the preset's
``[output] png_compression``: the same pixels whatever the choice, one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from tests.points_preset import Z, points_pair_args

from hol2lfd_qt.cli import main
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.io.views import sha256_file


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return points_pair_args(tmp_path_factory.mktemp("holo"), bit_depth=16)


def sweep(files, out, *extra):
    args = ["sweep", *files, "--distance", str(Z), "--aperture", "6"]
    args += ["--h-range", "-10", "10", "--cols", "3", "--rows", "1", "-o", str(out), *extra]
    return main(args)


def test_every_choice_gives_the_same_pixels_and_true_hashes(files, tmp_path):
    sizes, pixels = {}, {}
    for choice in ("auto", "fast", "none", "small"):
        out = tmp_path / choice
        assert sweep(files, out, "--png-compression", choice) == 0
        doc = json.loads((out / "views.json").read_text())
        names = [v["file"] for v in doc["views"]]
        for v in doc["views"]:
            assert v["sha256"] == sha256_file(out / v["file"])
        sizes[choice] = sum((out / f).stat().st_size for f in names)
        pixels[choice] = [read_png(out / f) for f in names]
    for choice in ("fast", "none", "small"):
        assert all(
            np.array_equal(a, b) for a, b in zip(pixels["auto"], pixels[choice], strict=True)
        )
    raw = sum(p.nbytes for p in pixels["none"])
    assert sizes["none"] > raw  # stored: every sample is in the file
    assert sizes["small"] < sizes["none"] and sizes["fast"] < sizes["none"]
    assert sizes["auto"] in (sizes["fast"], sizes["none"])


def test_a_bad_choice_is_one_line_exit_2(files, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        sweep(files, tmp_path / "x", "--png-compression", "zip")
    assert err.value.code == 2
    assert "--png-compression" in capsys.readouterr().err


def test_timings_report_the_cost_per_view(files, tmp_path, capsys):
    assert sweep(files, tmp_path / "t", "--timings") == 0
    line = [x for x in capsys.readouterr().err.splitlines() if x.startswith("timings:")]
    assert len(line) == 1 and "2 more views" in line[0] and "s per view" in line[0]


def test_preset_png_compression_is_checked(tmp_path, capsys):
    from hol2lfd_qt.app.parse import recipe_from_dict
    from hol2lfd_qt.errors import PresetError

    cfg = tmp_path / "c.txt"
    save_config(NRSHConfig(wlen=(633e-9,), pixel_pitch=(0.4e-6,)), cfg)
    table = {"config": str(cfg), "real": "a.exr", "imag": "b.exr", "sweep": {"distance_m": Z}}
    ok = recipe_from_dict({**table, "output": {"png_compression": "none"}}, base_dir=tmp_path)
    assert ok.output.png_compression == "none"
    with pytest.raises(PresetError, match=r"output\.png_compression.*a string"):
        recipe_from_dict({**table, "output": {"png_compression": 3}}, base_dir=tmp_path)
    with pytest.raises(PresetError, match=r"output\.png_compression.*auto, fast, none, small"):
        recipe_from_dict({**table, "output": {"png_compression": "zip"}}, base_dir=tmp_path)
