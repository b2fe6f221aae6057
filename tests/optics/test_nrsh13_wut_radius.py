"""WUT display's colour alignment divides by the reference wave's radius (NRSH_PORT_2.md
§7.1): a config without ``ref_wave_rad`` is one line naming the field, before any view,
and the synthetic WUT hologram's config carries one (its views have no NaN)."""

from __future__ import annotations

import warnings

from hol2lfd_qt.cli import main
from hol2lfd_qt.io.png import read_png


def _synth_wut(tmp_path):
    assert main(["synth", str(tmp_path), "--family", "wut", "--size", "64"]) == 0
    cfg = next(tmp_path.glob("*_000.txt"))
    red = next(tmp_path.glob("*_R.bmp"))
    return red, cfg


def _render(red, cfg, out):
    return main(
        ["render", "--hologram", str(red), "--config", str(cfg), "--distance", "0.0004",
         "-o", str(out)]
    )  # fmt: skip


def test_the_synthetic_wut_config_aligns_its_colours_without_nan(tmp_path, capsys):
    red, cfg = _synth_wut(tmp_path)
    assert "ref_wave_rad" in cfg.read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # 0/0 in the shifts warned before
        assert _render(red, cfg, tmp_path / "v.png") == 0
    view = read_png(tmp_path / "v.png")
    assert view.shape[2] == 3 and view.max() > 0


def test_a_wut_config_without_the_radius_is_refused_before_work(tmp_path, capsys):
    red, cfg = _synth_wut(tmp_path)
    cfg.write_text(
        "".join(x for x in cfg.read_text().splitlines(True) if not x.startswith("ref_wave_rad"))
    )
    capsys.readouterr()
    assert _render(red, cfg, tmp_path / "v.png") == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "ref_wave_rad" in err and "reference wave's radius" in err
    assert not (tmp_path / "v.png").exists()
