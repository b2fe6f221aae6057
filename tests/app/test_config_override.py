"""Config overrides of presets and job files go through the parser's key rules and value
checks directly (``io.nrsh_config.override``), not through NRSH text: for every key and a
spread of values the result is the config the former round trip (write the config back to
NRSH text with the overridden lines, parse it again) made, and the same errors."""

from __future__ import annotations

import re
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hol2lfd_qt.app.checks import expect_number, expect_numbers, expect_str, join
from hol2lfd_qt.app.recipe import override_config
from hol2lfd_qt.errors import Hol2LFDError, PresetError
from hol2lfd_qt.io.nrsh_config import NRSHConfig, format_config, parse_config
from hol2lfd_qt.io.nrsh_config_parse import NUMERIC_KEYS, PORT_KEYS, STRING_KEYS


def _old_value(v, *, path, field):
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int | float):
        return repr(expect_number(v, path=path, field=field))
    if isinstance(v, list):
        return ", ".join(repr(x) for x in expect_numbers(v, path=path, field=field))
    s = expect_str(v, path=path, field=field, max_chars=1000)
    if any(c in s for c in "\n\r:#") or not s.strip():
        raise PresetError(
            f"expected a number, a list of numbers or a word, got {s!r:.60}", path=path, field=field
        )
    return s


def old_override(base, overrides, *, path, field, name):
    """The former implementation: NRSH text written back and parsed again."""
    if base is not None and not overrides:
        return base
    keys = {str(k).lower() for k in overrides}
    kept = []
    if base is not None:
        kept = [
            ln
            for ln in format_config(base).splitlines(keepends=True)
            if ln.split(":", 1)[0].strip().lower() not in keys
        ]
    for k in overrides:
        if not str(k).replace("_", "").isalnum():
            raise PresetError(
                f"not an NRSH key: {str(k)!r:.60}", path=path, field=join(field, str(k)[:60])
            )
    text = "".join(kept) + "".join(
        f"{k} : {_old_value(v, path=path, field=join(field, k))}\n" for k, v in overrides.items()
    )
    try:
        return parse_config(
            text,
            path=base.path if base is not None else path,
            name=base.name if base is not None else name,
        )
    except Hol2LFDError as err:
        raise PresetError(f"config: {err}", path=path, field=field) from err


BASE = parse_config(
    "wlen : 633e-9, 532e-9, 460e-9\npixel_pitch : 4e-6\nmethod : asm\nzero_pad : 1\n"
    "perc_value : 99.5\nbit_depth : 16\nimg_flt : L\ndc_filter_size : 0.15\n",
    path="/data/base.txt",
)
KEYS = (*NUMERIC_KEYS, *STRING_KEYS, *PORT_KEYS, "pitch", "Wlen", "BIT_DEPTH", "cues",
        "clip_min", "name_prefix", "flt", "method")  # fmt: skip
VALUES = st.one_of(
    st.booleans(),
    st.integers(-20, 20),
    st.sampled_from([0, 1, 8, 16, 50.0, 100.5, -1.0, 4e-6, 5.32e-7, 1e308, 10**400]),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.lists(st.sampled_from([4e-6, 5e-6, 6.33e-7, 5.32e-7, 4.6e-7, 1.0, 0.0]), max_size=4),
    st.lists(st.just(1.0), min_size=64, max_size=66),
    st.sampled_from(
        [
            "asm",
            "FRESNEL",
            "fourier-fresnel",
            "rays",
            "L",
            "R",
            "wut",
            "h",
            "hann",
            "1,2",
            "1 2",
            "a b",
            "",
            " ",
            "x:y",
            "1,a",
            "true",
            "False",
            "5e-7,5e-7,5e-7",
            "nan",
            "1e400",
        ]
    ),  # fmt: skip
)


def _outcome(fn, base, overrides, path):
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        try:
            cfg = fn(base, overrides, path=path, field="job[1].config", name="inline")
        except PresetError as err:
            # the text route named the line of its own text: the only difference
            text = re.sub(r"(\.txt|\.toml|<config>):\d+", r"\1", str(err))
            return ("error", err.field, text, len(seen))
    return ("config", cfg, cfg.name, str(cfg.path), len(seen))


@settings(max_examples=400, deadline=None)
@given(
    keys=st.lists(st.sampled_from(KEYS), min_size=1, max_size=3, unique=True),
    values=st.lists(VALUES, min_size=3, max_size=3),
    with_base=st.booleans(),
)
def test_override_equals_the_text_round_trip(keys, values, with_base):
    overrides = dict(zip(keys, values, strict=False))
    base = BASE if with_base else None
    path = "/jobs/j.toml"
    old = _outcome(old_override, base, overrides, path)
    new = _outcome(override_config, base, overrides, path)
    assert new == old


@pytest.mark.parametrize("key", KEYS)
@pytest.mark.parametrize("value", [True, 16, 0.5, [5e-6], [6.33e-7, 5.32e-7, 4.6e-7], "L", []])
def test_every_key_gives_the_round_trip_config(key, value):
    for base in (BASE, None):
        extra = {} if base is not None else {"wlen": 5.32e-7, "pixel_pitch": 4e-6, "method": "asm"}
        overrides = {**{k: v for k, v in extra.items() if k != key.lower()}, key: value}
        old = _outcome(old_override, base, overrides, "/jobs/j.toml")
        assert _outcome(override_config, base, overrides, "/jobs/j.toml") == old


def test_overrides_write_no_text(monkeypatch):
    import hol2lfd_qt.io.nrsh_config as nc

    def no_text(*a, **k):
        raise AssertionError("config written back to text")

    monkeypatch.setattr(nc, "format_config", no_text)
    monkeypatch.setattr(nc, "parse_config", no_text)
    cfg = override_config(
        BASE, {"perc_value": 98, "img_flt": "R"}, path=None, field="config", name="x"
    )
    assert cfg == NRSHConfig(**{**{f: getattr(BASE, f) for f in ("wlen", "pixel_pitch", "method",
                             "zero_pad", "bit_depth")}, "perc_value": 98.0},
                             extra={"img_flt": "R", "dc_filter_size": (0.15,)}, name="base")  # fmt: skip
