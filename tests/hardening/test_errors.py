"""Errors keep what is wrong and where apart; the text is built from them.

Issue 21 item 5: the reason, path, field and line are attributes (as
:class:`json.JSONDecodeError` keeps ``msg`` and ``pos``), the text is made by ``__str__``,
a layer re-labels with :meth:`~hol2lfd_qt.errors.Hol2LFDError.relabel` (no
``str(err).split(": ")`` anywhere in the source), and checks of user input in the core
raise domain errors that are still the ValueError/TypeError they were.
"""

from __future__ import annotations

import ast
import contextlib
import io
import pickle
from pathlib import Path

import numpy as np
import pytest

from hol2lfd_qt import cli
from hol2lfd_qt.errors import (
    ConfigError,
    DeviceError,
    FileRefusedError,
    Hol2LFDError,
    HologramFileError,
    InputFileError,
    InvalidType,
    InvalidValue,
    ParameterError,
    PresetError,
)

SRC = Path(__file__).resolve().parents[2] / "src" / "hol2lfd_qt"


def test_the_texts_are_built_from_the_attributes():
    err = ConfigError("expected a number", path="a/c.txt", field="wlen", line=3)
    assert (err.reason, err.path, err.field, err.line) == ("expected a number", Path("a/c.txt"), "wlen", 3)  # fmt: skip
    assert str(err) == "a/c.txt:3, field 'wlen': expected a number"
    assert str(ConfigError("x", field="f")) == "field 'f': x"
    assert str(ConfigError("x", path="p")) == "p: x"
    assert str(ConfigError("a: b")) == "a: b"
    assert str(ParameterError("expected 1..64", field="--cols")) == "--cols: expected 1..64"
    assert str(ParameterError("plain")) == "plain"
    assert str(InputFileError("not a PNG file", path="v.png")) == "v.png: not a PNG file"
    e = HologramFileError("r.exr: not found", "r.exr", "i.exr")
    assert str(e) == "r.exr: not found" and e.paths == (Path("r.exr"), Path("i.exr"))
    d = DeviceError("no service", code=3, transport="bridge")
    assert (str(d), d.code, d.transport) == ("no service", 3, "bridge")


def test_the_reason_survives_a_colon_in_the_path_and_in_the_message():
    """What string surgery got wrong: a path with ': ' in it, a reason with ': '."""
    err = PresetError("expected 2 values: got 3", path="odd: name.toml", field="sweep.h_range_deg")
    again = err.relabel(field="job[0].sweep.h_range_deg")
    assert again.reason == "expected 2 values: got 3"
    assert str(again) == "odd: name.toml, field 'job[0].sweep.h_range_deg': expected 2 values: got 3"  # fmt: skip


def test_relabel_copies_and_converts():
    err = PresetError("expected a number", path="p.toml", field="sweep.distance_m", line=7)
    flag = err.relabel(ParameterError, field="--distance")
    assert type(flag) is ParameterError and str(flag) == "--distance: expected a number"
    moved = err.relabel(path="q.toml", line=None)
    assert type(moved) is PresetError and str(moved) == "q.toml, field 'sweep.distance_m': expected a number"  # fmt: skip
    assert str(err) == "p.toml:7, field 'sweep.distance_m': expected a number"  # unchanged
    as_preset = ParameterError("unknown model", field="device").relabel(PresetError, path="x.toml")
    assert str(as_preset) == "x.toml, field 'device': unknown model"
    with pytest.raises(TypeError, match="line"):
        ParameterError("x").relabel(line=3)


@pytest.mark.parametrize(
    "err",
    [
        ConfigError("m", path="p", field="f", line=2),
        PresetError("m", path="p", field="f"),
        ParameterError("m", field="--x"),
        HologramFileError("m", "a", "b"),
        FileRefusedError("is a FIFO", path="p"),
        InvalidValue("bad pitch"),
        DeviceError("m", code=1, transport="service"),
    ],
    ids=lambda e: type(e).__name__,
)
def test_errors_pickle_with_their_text(err):
    """Batch workers send errors across processes."""
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err) and str(back) == str(err)
    assert back.__dict__ == err.__dict__


def _surgery(tree: ast.AST) -> list[int]:
    """Lines of ``str(<error>).split(<text with ':'>)`` (or partition) in ``tree``."""
    lines = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
            continue
        inner = node.func.value
        if (
            node.func.attr in ("split", "rsplit", "partition", "rpartition")
            and isinstance(inner, ast.Call)
            and getattr(inner.func, "id", None) == "str"
            and inner.args
            and isinstance(inner.args[0], ast.Name)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and ":" in str(node.args[0].value)
        ):
            lines.append(node.lineno)
    return lines


def test_no_string_surgery_on_errors_in_the_source():
    """No ``str(err).split(": ")`` / ``.partition(": ")`` of an error's text in src."""
    found = [
        f"{path.relative_to(SRC)}:{n}"
        for path in sorted(SRC.rglob("*.py"))
        for n in _surgery(ast.parse(path.read_text(encoding="utf-8")))
    ]
    assert found == []


def test_the_surgery_check_can_fail():
    probe = "try:\n    pass\nexcept Exception as err:\n    m = str(err).split(': ', 1)[-1]\n"
    probe += "w = str(exc).partition(':')\nfine = ' '.join(str(err).split())\n"
    assert sorted(_surgery(ast.parse(probe))) == [4, 5]


# -- checks on user input raise domain errors ---------------------------------------------------


def _user_input_errors():
    from hol2lfd_qt.gui.sht_jobs import example_object
    from hol2lfd_qt.hologram import Hologram
    from hol2lfd_qt.io.png import compressor
    from hol2lfd_qt.synth.layered import Layer, layered_hologram
    from hol2lfd_qt.synth.points import PointSource, point_cloud_hologram

    f = np.zeros((4, 4, 3), np.complex64)
    lay = Layer(depth_m=-1.0, amplitude=np.ones((4, 4)), mask=np.ones((4, 4), bool))
    return {
        "pitch": (lambda: Hologram(f, pitch=0.0, wavelengths=(6e-7, 5e-7, 4e-7)), InvalidValue),
        "wavelengths": (lambda: Hologram(f, pitch=1e-6, wavelengths=(6e-7,)), InvalidValue),
        "shape": (lambda: Hologram(np.zeros((2, 2, 2, 2)), 1e-6, (6e-7,)), InvalidValue),
        "not-array": (lambda: Hologram([[1]], 1e-6, (6e-7,)), InvalidType),
        "compressor": (lambda: compressor("zip-99"), InvalidValue),
        "layer-depth": (lambda: layered_hologram([lay], pitch_m=1e-6), InvalidValue),
        "no-layer": (lambda: layered_hologram([], pitch_m=1e-6), InvalidValue),
        "point-depth": (
            lambda: point_cloud_hologram([PointSource(0, 0, -1)], shape=(4, 4), pitch_m=1e-6),
            InvalidValue,
        ),  # fmt: skip
        "example": (lambda: example_object("nope", size_m=1e-3, wavelength_m=6e-7), InvalidValue),
    }


@pytest.mark.parametrize("case", sorted(_user_input_errors()))
def test_checks_on_user_input_raise_domain_errors(case):
    make, kind = _user_input_errors()[case]
    with pytest.raises(kind) as info:
        make()
    err = info.value
    assert isinstance(err, Hol2LFDError)  # the CLI: one line, exit 2
    assert isinstance(err, ValueError if kind is not InvalidType else TypeError)  # as before


def test_a_domain_error_from_the_core_is_one_line_through_the_cli(monkeypatch):
    """What used to be "internal error ... (traceback saved to ...)" exit 1."""
    from hol2lfd_qt.hologram import Hologram

    def info(args):
        Hologram(np.zeros((4, 4, 3), np.complex64), pitch=-1.0, wavelengths=(6e-7,) * 3)

    parser = cli.build_parser()
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    for action in parser._subparsers._group_actions:
        action.choices["info"].set_defaults(func=info)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = cli.main(["info", "r.exr", "i.exr"])
    assert rc == 2
    assert err.getvalue().startswith("hol2lfd info: error: Hologram.pitch must be")
    assert err.getvalue().count("\n") == 1 and "internal error" not in err.getvalue()


def test_a_field_with_a_newline_stays_on_one_line():
    """Found by the slow CTC-file fuzzing: an unknown TOML key "\\n" named in the field."""
    err = PresetError("unknown key", path="h.toml", field="config.\n")
    assert str(err) == "h.toml, field 'config.\\n': unknown key"
    assert str(ParameterError("x", field="a\tb")) == "a\\tb: x"
    assert err.field == "config.\n"  # the attribute keeps the key as it is
