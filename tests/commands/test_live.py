"""``hol2lfd live``: the points pair on the mock HoloPlay Service, changes read from stdin,
each printed when its coarse and full quilts are shown; bad lines one line naming the
field; nothing written to the working folder."""

from __future__ import annotations

import io
import re

import numpy as np
from PIL import Image
from tests.commands.conftest import Z

from hol2lfd_qt.cli import main


def _run(monkeypatch, args, stdin: str) -> int:
    monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    return main(args)


def test_live_reads_changes_from_stdin_and_shows_coarse_then_full(
    pair_args, tmp_path, monkeypatch, capsys
):
    from hol2lfd_qt.lgp.mock import MockService

    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    lines = (
        "h_range_deg=-12,12\n\nbogus=1\naperture_deg=95\naperture_deg=4\nquit\nview=orthographic\n"
    )
    flags = ["--distance", repr(Z), "--cols", "8", "--rows", "1", "--h-range", "-10", "10"]
    with MockService() as mock:
        rc = _run(
            monkeypatch,
            [
                "live",
                *pair_args,
                *flags,
                "--transport",
                "service",
                "--address",
                mock.address,
                "--coarse-views",
                "3",
            ],
            lines,
        )
        shown = [np.asarray(Image.open(io.BytesIO(r.bin))) for r in mock.shown]
    assert rc == 0
    out, err = capsys.readouterr()
    events = re.findall(
        r"^change (\d+) \((.*?)\): (coarse quilt shown|full quilt shown|cancelled)", out, re.M
    )
    by_change: dict[str, list[str]] = {}
    for n, _label, what in events:
        by_change.setdefault(n, []).append(what.split()[0])
    assert set(by_change) == {"1", "2", "3"}  # start, the range, the aperture; not after quit
    for kinds in by_change.values():  # coarse before full; a cancelled change ends there
        assert kinds in (["coarse", "full"], ["coarse", "cancelled"], ["cancelled"]), kinds
    assert by_change["3"] == ["coarse", "full"]
    assert "change 3 (aperture_deg=4): full quilt shown" in out
    assert "coarse: 3 of 8 views" in out
    bad = [ln for ln in err.splitlines() if ln.startswith("live: ") and "showing on" not in ln]
    assert len(bad) == 2
    assert bad[0].startswith("live: bogus: unknown change")
    assert bad[1].startswith("live: aperture_deg: expected")
    assert len(shown) == sum(k.count("coarse") + k.count("full") for k in by_change.values())
    assert list(work.iterdir()) == []  # nothing written where it ran
    # the last quilt shown is the one `sweep --quilt-only` writes for the final parameters
    final = ["--h-range", "-12", "12", "--aperture", "4", "--quilt-only", "-o", str(tmp_path / "q")]
    assert main(["sweep", *pair_args, *flags, *final]) == 0
    (quilt,) = (tmp_path / "q").glob("*.png")
    assert np.array_equal(shown[-1], np.asarray(Image.open(quilt).convert("RGB")))


def test_live_input_errors_are_one_line(pair_args, monkeypatch, capsys):
    rc = _run(monkeypatch, ["live", *pair_args, "--coarse-views", "-1"], "quit\n")
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--coarse-views" in err[0]
