"""Nested values of the wrong type in the quilt records (issue 25, item 1): the text
chunk's ``go`` record and ``layout``, the sidecar's ``quilt_settings``: one line naming the
file and the field, exit 2, through every command that reads a quilt."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.quilt.io import load_quilt, quilt_layout_of, sidecar_path

from .test_io_hardening import LAYOUT, png_with_text

WRONG = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=5),
    st.floats(allow_nan=False, allow_infinity=False),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


def _go_record(go) -> str:
    return json.dumps({"format": "hol2lfd-quilt/1", "layout": LAYOUT.to_dict(), "go": go})


@pytest.mark.parametrize(
    "argv",
    [
        ["interleave", "Q", "--device", "go", "-o", "OUT/n.png"],
        ["send", "Q", "--transport", "file", "--address", "OUT"],
        ["export-go", "OUT/go", "Q"],
    ],
    ids=["interleave", "send-file", "export-go"],
)
@pytest.mark.parametrize("go", ["x", 3, None, [1, 2], {"viewX": "4", "viewY": 3}])
def test_a_go_record_of_the_wrong_type_is_one_line_exit_2(tmp_path, capsys, argv, go):
    path = png_with_text(tmp_path / "q_qs4x3a0.75.png", _go_record(go))
    (tmp_path / "out").mkdir()
    argv = [str(path) if a == "Q" else a.replace("OUT", str(tmp_path / "out")) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "q_qs4x3a0.75.png" in err[0] and "quilt_settings" in err[0]
    assert "AttributeError" not in err[0] and "Traceback" not in err[0]


GO_RECORDS = st.one_of(
    WRONG,
    st.fixed_dictionaries(
        {},
        optional={
            "viewX": WRONG | st.integers(),
            "viewY": WRONG | st.integers(),
            "aspect": WRONG | st.floats(allow_nan=False, allow_infinity=False),
            "viewTotal": WRONG,
        },
    ),
)
TEXT_RECORDS = st.fixed_dictionaries(
    {
        "layout": st.one_of(
            WRONG,
            st.fixed_dictionaries(
                {},
                optional={
                    k: WRONG | st.integers(-5, 5000)
                    for k in ("cols", "rows", "width", "height", "aspect")
                },
            ),
        )
    },
    optional={"go": GO_RECORDS, "metadata": WRONG, "format": WRONG},
)
SIDECARS = st.fixed_dictionaries(
    {},
    optional={
        "quilt_settings": GO_RECORDS,
        "layout": WRONG,
        "metadata": WRONG,
        "mediaType": WRONG,
        "focus": WRONG,
    },
)
FIXTURE_OK = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]


def _check(path):
    for reader in (quilt_layout_of, load_quilt):
        try:
            reader(path)
        except ParameterError as err:
            assert "\n" not in str(err) and path.name in str(err)


def _text_case(tmp_path, record):
    _check(png_with_text(tmp_path / "t_qs4x3a0.75.png", json.dumps(record, allow_nan=False)))


def _sidecar_case(tmp_path, record):
    import numpy as np
    from PIL import Image

    path = tmp_path / "s.jpg"
    if not path.exists():
        Image.fromarray(np.zeros((LAYOUT.height, LAYOUT.width, 3), np.uint8)).save(path)
    sidecar_path(path).write_text(json.dumps(record, allow_nan=False))
    _check(path)


@settings(max_examples=150, deadline=None, suppress_health_check=FIXTURE_OK)
@given(record=TEXT_RECORDS)
def test_fuzz_text_chunk_records(tmp_path, record):
    _text_case(tmp_path, record)


@settings(max_examples=150, deadline=None, suppress_health_check=FIXTURE_OK)
@given(record=SIDECARS)
def test_fuzz_sidecar_records(tmp_path, record):
    _sidecar_case(tmp_path, record)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(record=TEXT_RECORDS)
def test_fuzz_text_chunk_records_long(tmp_path, record):
    _text_case(tmp_path, record)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(record=SIDECARS)
def test_fuzz_sidecar_records_long(tmp_path, record):
    _sidecar_case(tmp_path, record)
