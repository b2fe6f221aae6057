"""Hypothesis fuzzing of the quantised-hologram loader (``.npz`` from ``ctc quantise``):
bytes flipped, integers rewritten, files cut, and members of the wrong type, shape or
dtype must load or raise one HologramFileError naming the file; never another error."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.cli import main
from hol2lfd_qt.ctc.files import load_field
from hol2lfd_qt.ctc.probe import probe_field
from hol2lfd_qt.ctc.quantise import Quantised, quantise_field, save_quantised
from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io.nrsh_config import NRSHConfig

CONFIG = NRSHConfig(name="fz", wlen=(640e-9, 532e-9, 473e-9), pixel_pitch=(1e-6,))
_GOOD: dict = {}


def good() -> Quantised:
    if "q" not in _GOOD:
        rng = np.random.default_rng(4)
        f = rng.normal(size=(12, 10, 3)) + 1j * rng.normal(size=(12, 10, 3))
        _GOOD["q"] = quantise_field(f, 6)
    return _GOOD["q"]


def good_bytes(compressed: bool) -> bytes:
    key = ("bytes", compressed)
    if key not in _GOOD:
        q = good()
        buf = io.BytesIO()
        save = np.savez_compressed if compressed else np.savez
        save(buf, real=q.real, imag=q.imag, clip_points=q.clip_points, bits=np.int64(q.bits))
        _GOOD[key] = buf.getvalue()
    return _GOOD[key]


# members of the wrong kind: each value replaces one member of a good file
WRONG = {
    "clip_points": [np.array(-1), np.array([1.0, 2.0]), np.array(["a", "b", "c"]),
                    np.array([np.nan, 1, 1]), np.array([-1.0, 1, 1]), np.zeros((3, 1))],
    "bits": [np.array(3.5), np.array([8]), np.array(0), np.array(40), np.array("8"),
             np.array(True), np.array(2)],
    "real": [np.zeros((12, 10), np.uint16), np.zeros((12, 10, 3), np.float32),
             np.zeros((12, 10, 2), np.uint16), np.zeros((0, 10, 3), np.uint16),
             np.array(7), np.full((12, 10, 3), 65535, np.uint16)],
    "imag": [np.zeros((10, 12, 3), np.uint16), np.array([None, 1], dtype=object)],
}  # fmt: skip


@st.composite
def member_case(draw):
    name = draw(st.sampled_from(sorted(WRONG) + ["missing"]))
    if name == "missing":
        return ("missing", draw(st.sampled_from(["real", "imag", "clip_points", "bits"])))
    return ("wrong", name, draw(st.integers(0, len(WRONG[name]) - 1)))


@st.composite
def byte_case(draw):
    compressed = draw(st.booleans())
    n = len(good_bytes(compressed))
    kind = draw(st.sampled_from(["flip", "int32", "cut"]))
    if kind == "cut":
        return ("bytes", compressed, [("cut", draw(st.integers(0, n - 1)))])
    edits = []
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, n - 4))
        if kind == "int32":
            v = draw(st.sampled_from([0, -1, 1, 2**31 - 1, -(2**31), 65535, 10**9]))
            edits.append(("int32", at, v))
        else:
            edits.append(("byte", at, draw(st.integers(0, 255))))
    return ("bytes", compressed, edits)


CASE = st.one_of(byte_case(), member_case())


def write_case(case, path) -> None:
    if case[0] == "bytes":
        b = bytearray(good_bytes(case[1]))
        for e in case[2]:
            if e[0] == "cut":
                del b[e[1] :]
            elif e[0] == "int32":
                b[e[1] : e[1] + 4] = int(e[2]).to_bytes(4, "little", signed=True)
            else:
                b[e[1]] = e[2]
        path.write_bytes(bytes(b))
        return
    q = good()
    members = {"real": q.real, "imag": q.imag, "clip_points": q.clip_points,
               "bits": np.int64(q.bits)}  # fmt: skip
    if case[0] == "missing":
        del members[case[1]]
    else:
        members[case[1]] = WRONG[case[1]][case[2]]
    with open(path, "wb") as fh:
        np.savez(fh, **members)


def check_case(case, folder) -> str:
    """Load the case (and read its header as ``ctc compare`` does first): a field, or
    one HologramFileError line naming the file; a file that loads passes the header
    check with its shape."""
    path = folder / "fz.npz"
    write_case(case, path)
    try:
        shape = probe_field(path, CONFIG)
    except HologramFileError as err:
        msg = str(err)
        assert "\n" not in msg and str(path) in msg, msg
        shape = None
    try:
        h = load_field(path, CONFIG)
    except HologramFileError as err:
        msg = str(err)
        assert "\n" not in msg and str(path) in msg, msg
        assert "Traceback" not in msg
        return "refused"
    assert h.field.dtype == np.complex64 and h.field.shape == (12, 10, 3)
    assert np.all(np.isfinite(h.field))
    assert shape == (12, 10, 3)
    return "loaded"


FUZZ = settings(
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@FUZZ
@given(case=CASE)
def test_fuzz_damaged_quantised_files_load_or_give_one_clear_error(case, tmp_path):
    check_case(case, tmp_path)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=list(HealthCheck))
@given(case=CASE)
def test_fuzz_slow_ten_thousand_quantised_files(case, tmp_path):
    event(check_case(case, tmp_path))  # --hypothesis-show-statistics: loaded/refused


def test_every_wrong_member_is_refused_naming_it(tmp_path):
    for name, values in WRONG.items():
        for i in range(len(values)):
            if name == "bits" and values[i].shape == () and values[i].dtype.kind in "iu":
                if 1 <= int(values[i]) <= 16 and int(values[i]) >= 6:
                    continue  # a valid bit depth for these codes
            path = tmp_path / "fz.npz"
            write_case(("wrong", name, i), path)
            with pytest.raises(HologramFileError, match=f"{name}|real|imag") as info:
                load_field(path, CONFIG)
            assert str(path) in str(info.value)


def test_the_good_file_loads_as_its_dequantised_field(tmp_path):
    path = tmp_path / "ok.npz"
    save_quantised(good(), path)
    h = load_field(path, CONFIG)
    assert np.array_equal(h.field, good().dequantise())


@pytest.mark.parametrize(
    ("case", "msg"),
    [
        (("wrong", "clip_points", 0), "member 'clip_points': expected 3 complex value(s)"),
        (("bytes", True, [("byte", 300, 0x55), ("byte", 301, 0xAA)]), "fz.npz: not a quantised"),
    ],
)
def test_compare_with_a_damaged_quantised_file_is_one_line_exit_2(
    case, msg, tiny, tmp_path, capsys
):
    _ctc, toml, npy = tiny
    bad = tmp_path / "fz.npz"
    write_case(case, bad)
    assert main(["ctc", "compare", str(npy), str(bad), "-p", str(toml)]) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and str(bad) in err and "\n" not in err and "Traceback" not in err, err
