"""``quilt``, ``export-go`` and ``sht views``: the one layout rule, distinct flag names."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from hol2lfd_qt.app.quilts import layout_for
from hol2lfd_qt.cli import main

CSV = "x,y,z,amplitude_re,amplitude_im\n-2e-6,1e-6,-1e-6,1,0\n0,-1.5e-6,0,0.5,0.5\n"


def _views(folder, n=2):
    folder.mkdir()
    for i in range(n):
        Image.fromarray(np.full((40, 30), 40 * i, np.uint8)).save(folder / f"v{i}.png")
    return folder


def test_quilt_for_a_device_is_the_layout_rule(tmp_path, capsys):
    views = _views(tmp_path / "views")
    assert main(["quilt", str(views), "--cols", "2", "--rows", "1", "--device", "go"]) == 0
    want = layout_for(2, 1, "go")
    quilt = next(views.glob("*_qs2x1a*.png"))
    with Image.open(quilt) as im:
        assert im.size == (want.width, want.height)
    assert f"a{want.aspect:g}" in quilt.name


def test_export_go_display_focus_and_its_old_spelling(tmp_path, capsys):
    views = _views(tmp_path / "views")
    assert main(["quilt", str(views), "--cols", "2", "--rows", "1"]) == 0
    quilt = next(views.glob("*_qs*.png"))
    sides = []
    for flag in ("--display-focus", "--focus"):
        out = tmp_path / flag.strip("-")
        assert main(["export-go", str(out), str(quilt), flag, "-0.25"]) == 0
        side = next(p for p in out.iterdir() if p.suffix == ".json")
        sides.append(json.loads(side.read_text())["focus"])
    assert sides == [-0.25, -0.25]


def test_sht_views_quilt_follows_the_device(tmp_path, capsys):
    csv = tmp_path / "two.csv"
    csv.write_text(CSV)
    argv = ["sht", "views", str(csv), "--wavelength", "0.5e-6", "--radius", "8e-6"]
    argv += ["--h-range", "-10", "10", "--cols", "2", "--rows", "1", "--aperture", "12"]
    assert main([*argv, "--quilt", "--device", "go", "-o", str(tmp_path / "o")]) == 0
    want = layout_for(2, 1, "go")
    quilt = next((tmp_path / "o").glob("two_qs2x1a*.png"))
    with Image.open(quilt) as im:
        assert im.size == (want.width, want.height)
