"""``focus`` and ``info`` take the pair as ``--real/--imag`` like render/sweep; the two
positional paths are the old spelling, with the same result."""

from __future__ import annotations

import json

from tests.points_preset import Z

from hol2lfd_qt.cli import main


def test_focus_flags_and_positional_pair_agree(pair, capsys):
    real, imag, cfg = pair
    z = ["--z-range", str(0.6 * Z), str(1.5 * Z)]
    assert main(["focus", "--real", str(real), "--imag", str(imag), "--config", str(cfg), *z]) == 0
    by_flags = capsys.readouterr().out
    assert main(["focus", str(real), str(imag), "--config", str(cfg), *z]) == 0
    assert capsys.readouterr().out == by_flags
    best = float(by_flags.split("best distance:")[1].split()[0])
    assert 0.6 * Z < best < 1.5 * Z


def test_focus_without_input_names_the_flag(capsys):
    assert main(["focus", "--z-range", "0.001", "0.002"]) == 2
    err = capsys.readouterr().err
    assert "--real: missing --real, --imag, --config (or give --preset)" in err


def test_info_flags_and_positional_pair_agree(pair, capsys):
    real, imag, cfg = pair
    assert (
        main(["info", "--real", str(real), "--imag", str(imag), "--config", str(cfg), "--json"])
        == 0
    )
    by_flags = json.loads(capsys.readouterr().out)
    assert main(["info", str(real), str(imag), "--config", str(cfg), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == by_flags
    assert (by_flags["width"], by_flags["height"]) == (128, 128)


def test_info_refuses_both_spellings_at_once(pair, capsys):
    real, imag, _ = pair
    assert main(["info", str(real), str(imag), "--real", str(real), "--imag", str(imag)]) == 2
    assert "either as REAL IMAG or as --real/--imag" in capsys.readouterr().err
