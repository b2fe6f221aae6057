"""``hol2lfd sweep``: flags from the parameter table, the recipe's outputs honoured."""

from __future__ import annotations

import json

import pytest
from tests.points_preset import write_points_preset

from hol2lfd_qt.cli import main


def test_a_preset_without_views_writes_only_its_quilt(tmp_path, capsys):
    preset = write_points_preset(tmp_path, tmp_path)
    preset.write_text(preset.read_text() + "[output]\nviews = false\n")
    out = tmp_path / "out"
    rc = main(["sweep", "--preset", str(preset), "--data-dir", str(tmp_path), "-o", str(out)])
    assert rc == 0, capsys.readouterr().err
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert [n for n in names if n.endswith(".png")] == ["pts_qs4x1a0.75.png"]
    assert "views.json" not in names


def test_the_same_preset_with_views_writes_them(tmp_path, capsys):
    preset = write_points_preset(tmp_path, tmp_path)
    out = tmp_path / "out"
    rc = main(["sweep", "--preset", str(preset), "--data-dir", str(tmp_path), "-o", str(out)])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "views.json").read_text())
    assert len(doc["views"]) == 2 and doc["skipped"] == [0, 3]


@pytest.mark.parametrize(
    "flags, needle",
    [
        (["--aperture", "8x8"], "--aperture: pixel-mode apertures are for single views"),
        (["--cols", "300"], "--cols: expected an integer, 1 <= x <= 256, got 300"),
        (["--h-range", "-95", "10"], "--h-range: expected (min, max) in degrees, -89 < x < 89"),
        (["--device", "nope"], "--device: unknown Looking Glass model 'nope'"),
    ],
)
def test_bad_flags_are_one_line(pair_args, tmp_path, capsys, flags, needle):
    argv = ["sweep", *pair_args, "--distance", "0.001", *flags, "-o", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err
    assert not (tmp_path / "o").exists()


def test_a_preset_refuses_a_value_with_the_flags_words(tmp_path, capsys):
    preset = write_points_preset(tmp_path, tmp_path)
    preset.write_text(preset.read_text().replace("cols = 4", "cols = 300"))
    rc = main(["sweep", "--preset", str(preset), "--data-dir", str(tmp_path), "-o", str(tmp_path)])
    assert rc == 2
    err = capsys.readouterr().err
    assert "field 'sweep.cols': expected an integer, 1 <= x <= 256, got 300" in err
