"""``hol2lfd render``: tagged apertures and viewpoints from the flags to the engine."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from tests.points_preset import Z

from hol2lfd_qt.cli import main


def _render(argv, capsys):
    rc = main(["render", *argv])
    out, err = capsys.readouterr()
    return rc, out.strip(), err.strip()


def test_pixel_mode_positions_by_h_pos_match_the_old_spelling(pair_args, tmp_path, capsys):
    a = ["--distance", str(Z), "--aperture", "64x64"]
    rc, new, _ = _render([*pair_args, *a, "--h-pos", "0.5", "-o", str(tmp_path / "n")], capsys)
    assert rc == 0
    rc, old, _ = _render([*pair_args, *a, "--h-angle", "0.5", "-o", str(tmp_path / "o")], capsys)
    assert rc == 0
    # NRSH's name holds the position and the window size, and both spellings agree
    assert new.endswith(f"pts_000_0.5_0_[64x64]_{Z:g}.png")
    with Image.open(new) as a_img, Image.open(old) as b_img:
        x, y = np.asarray(a_img), np.asarray(b_img)
    assert x.shape == (128, 128, 3) and np.array_equal(x, y)


def test_a_window_moved_by_h_pos_shows_another_part(pair_args, tmp_path, capsys):
    a = ["--distance", str(Z), "--aperture", "64x64"]
    imgs = []
    for h in ("-1", "1"):
        rc, path, _ = _render([*pair_args, *a, "--h-pos", h, "-o", str(tmp_path / h)], capsys)
        assert rc == 0
        with Image.open(path) as im:
            imgs.append(np.asarray(im).astype(float))
    assert not np.array_equal(imgs[0], imgs[1])


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--h-pos", "0.5"], "--h-pos: --h-pos/--v-pos place a pixel-mode aperture"),
        (["--aperture", "64x64", "--h-pos", "2"], "--h-pos: expected a number, -1 <= x <= 1"),
        (["--aperture", "64x64", "--h-angle", "2"], "--h-angle: expected a number, -1 <= x <= 1"),
        (["--h-angle", "100"], "--h-angle: expected a number of degrees, -89 < x < 89"),
        (["--aperture", "six"], "--aperture: expected DEG or RxC samples"),
        (["--aperture", "95"], "--aperture: expected a number of degrees, 0 <= x < 89"),
        (["--distance", "5000"], "--distance: expected a number of metres, -1000 <= x <= 1000"),
    ],
)
def test_bad_view_flags_are_one_line_naming_the_flag(pair_args, tmp_path, capsys, extra, needle):
    argv = [*pair_args, "--distance", str(Z), *extra, "-o", str(tmp_path / "x.png")]
    rc, _, err = _render(argv, capsys)
    assert rc == 2
    assert "\n" not in err and needle in err
    assert not (tmp_path / "x.png").exists()


def test_the_help_names_the_bounds_and_the_old_spellings(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--h-pos POS" in text and "-1 <= x <= 1" in text
    assert "--aperture DEG|RxC" in text and "0 <= x < 89" in text


def test_an_existing_output_is_refused_before_the_work_unless_overwrite(
    pair_args, tmp_path, capsys
):
    out = tmp_path / "v.png"
    argv = [*pair_args, "--distance", str(Z), "-o", str(out)]
    assert _render(argv, capsys)[0] == 0
    first = out.read_bytes()
    out.write_bytes(b"mine")
    rc, _, err = _render(argv, capsys)
    assert rc == 2 and f"--out: {out}: exists; use --overwrite to replace it" in err
    assert out.read_bytes() == b"mine"
    assert _render([*argv, "--overwrite"], capsys)[0] == 0
    assert out.read_bytes() == first
