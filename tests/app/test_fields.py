"""The parameter table (optics/fields.py) is the one source of a parameter's bounds and
error text: the CLI flags, the preset checker, SweepParams and the GUI's ranges read it."""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hol2lfd_qt.app.fields import FIELDS, SWEEP_FIELDS, check_table, spin_range
from hol2lfd_qt.app.parse import recipe_from_dict
from hol2lfd_qt.errors import ParameterError, PresetError
from hol2lfd_qt.optics.params import SweepParams

SRC = Path(__file__).resolve().parents[2] / "src" / "hol2lfd_qt"

CONFIG = {"wlen": [5e-7], "pixel_pitch": [1e-6], "method": "asm"}


def _table(**sweep):
    return {"real": "r.exr", "imag": "i.exr", "config": CONFIG, "sweep": sweep}


@pytest.mark.parametrize(
    "key, bad",
    [("aperture_deg", 89.0), ("cols", 257), ("distance_m", 1e4), ("h_range_deg", [0, 89])],
)
def test_one_text_on_every_route(key, bad):
    expected = FIELDS[key].expected()
    with pytest.raises(PresetError) as doc:
        recipe_from_dict(_table(**{"distance_m": 1e-3, key: bad}))
    assert f"field 'sweep.{key}': expected {expected}, got" in str(doc.value)
    kw = {"distance_m": 1e-3, key: tuple(bad) if isinstance(bad, list) else bad}
    with pytest.raises(ParameterError) as run:
        SweepParams(**kw)
    assert str(run.value).startswith(f"{key}: expected {expected}, got")


def test_bounds_are_the_ones_documented():
    # one bound per quantity (the GUI, the checker, SweepParams and the kernel used to differ)
    assert FIELDS["aperture_deg"].check(88.99) == 88.99
    for bad in (89.0, -0.1):
        with pytest.raises(ParameterError):
            FIELDS["aperture_deg"].check(bad)
    assert FIELDS["cols"].check(256) == 256 and FIELDS["distance_m"].check(-1000) == -1000.0


def test_gui_ranges_accept_their_ends_and_the_checker_refuses_beyond():
    for f in SWEEP_FIELDS:
        if f.kind not in ("float", "int") or f.lo is None:
            continue
        lo, hi, _, decimals = spin_range(f.name)
        assert f.check(lo) == lo and f.check(hi) == hi
        step = 10.0**-decimals if f.kind == "float" else 1
        with pytest.raises(ParameterError):
            f.check(hi + step)


def test_check_table_names_the_dotted_key():
    with pytest.raises(PresetError, match=r"field 'job\[1\].sweep.rows': expected an integer"):
        check_table({"rows": 1.5}, path=None, where="job[1].sweep")


#: A field added to the table in a copy of the package, and what it must show.
_NEW_FIELD = """
    Field(
        "focus_gain",
        "float",
        1.0,
        label="Focus gain",
        help="a parameter added by the test",
        lo=0.5,
        hi=2.0,
        flag="--focus-gain",
        metavar="G",
        step=0.1,
        decimals=2,
    ),
)

#: One view's own parameters"""

_PROBE = textwrap.dedent(
    """
    import contextlib, io, sys
    from hol2lfd_qt.cli import main
    from hol2lfd_qt.app.parse import recipe_from_dict
    from hol2lfd_qt.app.fields import spin_range
    from hol2lfd_qt.errors import PresetError
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            main(["sweep", "--help"])
        except SystemExit:
            pass
    print("HELP", " ".join(out.getvalue().split()))
    table = {"real": "r.exr", "imag": "i.exr", "sweep": {"distance_m": 1e-3, "focus_gain": 5},
             "config": {"wlen": [5e-7], "pixel_pitch": [1e-6], "method": "asm"}}
    try:
        recipe_from_dict(table)
    except PresetError as err:
        print("PRESET", err)
    table["sweep"]["focus_gain"] = 1.5
    print("VALUE", recipe_from_dict(table).sweep.focus_gain)
    print("SPIN", spin_range("focus_gain"))
    """
)


def test_a_field_added_to_the_table_reaches_help_presets_and_the_gui_range(tmp_path):
    copy = tmp_path / "src" / "hol2lfd_qt"
    shutil.copytree(SRC, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    fields = copy / "optics" / "fields.py"
    text = fields.read_text()
    anchor = "\n)\n\n#: One view's own parameters"
    assert text.count(anchor) == 1
    fields.write_text(text.replace(anchor, _NEW_FIELD))
    params = copy / "optics" / "params.py"
    text = params.read_text()
    anchor = "    float64_phase: bool = False\n"
    assert text.count(anchor) == 1
    params.write_text(text.replace(anchor, anchor + "    focus_gain: float = 1.0\n"))
    out = subprocess.run(
        [sys.executable, "-c", _PROBE],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(tmp_path / "src"), "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    lines = dict(ln.split(" ", 1) for ln in out.stdout.splitlines())
    assert "--focus-gain G a parameter added by the test (0.5 <= x <= 2)" in lines["HELP"]
    assert "field 'sweep.focus_gain': expected a number, 0.5 <= x <= 2, got 5" in lines["PRESET"]
    assert lines["VALUE"] == "1.5"
    assert lines["SPIN"] == "(0.5, 2.0, 0.1, 2)"
