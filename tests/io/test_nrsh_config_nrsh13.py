"""Configs as NRSH 13 loads them (docs/nrsh_port.md part 2 §2, §13): empty values, the first of
duplicate keys, substring keys, offaxisfilter and the WUT keys, NRSH's warning for keys it
does not accept, method RAYS refused; every config shape of the 56 JPEG Pleno configs."""

from __future__ import annotations

import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hol2lfd_qt.errors import ConfigError
from hol2lfd_qt.io.nrsh_config import load_config, parse_config
from hol2lfd_qt.io.nrsh_config_parse import NUMERIC_KEYS, STRING_KEYS, key_kind

BASE = "wlen : 640e-9, 532e-9, 473e-9\npixel_pitch : 0.4e-6\nmethod : ASM\n"


def _bcom(pv=97, apod=1):
    return (
        "wlen : 640e-9, 532e-9, 473e-9\npixel_pitch : 0.4e-6\nmethod : ASM\nzero_pad : 1\n"
        f"apod : {apod}\nperc_clip : 1\nperc_value : {pv}\nhist_stretch : 1\nsave_as_mat : 0\n"
        "show : 0\nsave_as_image : 1\nbit_depth : 16\nsave_intensity : 0\noffaxisfilter : h\n"
    )


def _emergimg(pitch, perc_clip=0, perc_value=""):
    return (
        f"wlen : 632.8e-9\npixel_pitch : {pitch}\nmethod : Fresnel\nzero_pad : 0\napod : 0\n"
        f"perc_clip : {perc_clip}\nperc_value : {perc_value}\nhist_stretch : 0\n"
        "save_as_mat : 0\nshow : 0\nsave_as_image : 1\nbit_depth : 16\nsave_intensity : 0\n"
        "offaxisfilter : h\n"
    )


def _interfere(pv="", off="h", method="ASM", extra=""):
    return (
        f"wlen : 633e-9, 532e-9, 460e-9\npixel_pitch : 1e-6\nmethod : {method}\nzero_pad : 1\n"
        f"apod : 0\nperc_clip : 1\nperc_value : {pv}\nhist_stretch : 1\nbit_depth : 8\n"
        f"offaxisfilter : {off}\n{extra}"
    )


DOLL = (
    "wlen : 632.8e-9, 532e-9, 460e-9\npixel_pitch : 3.45e-6\nmethod : Fourier-Fresnel\n"
    "ref_wave_rad : 1.06\nzero_pad : 0\napod : 0\nperc_clip : 1\nperc_value : 99.5\n"
    "hist_stretch : 1\nbit_depth : 8\ndc_filter_type : wut\ndc_filter_size : 0.15\n"
    "img_flt : L\nshift_yx_r : -6.6035018e-4, 77.407184e-6\n"
    "shift_yx_g : -3.1845007e-3, 6.1635088e-4\nshift_yx_b : 0, 0\noffaxisfilter : v\n"
)
MERMAID = (
    "wlen : 632.8e-9\npixel_pitch : 3.45e-6\nmethod : Fourier-Fresnel\nref_wave_rad : 0.350\n"
    "perc_clip : 1\nperc_value : 99\nhist_stretch : 1\ndc_filter_type : wut\n"
    "dc_filter_size : 0.1\nimg_flt :\noffaxisfilter : v\n"
)

#: (case, text, how many of the 56 configs have this shape)
SHAPES = [
    ("bcom ASM", _bcom(), 19),
    ("emergimg 2.2 um, empty perc_value", _emergimg(2.2e-6), 5),
    ("emergimg 4.4 um, empty perc_value", _emergimg(4.4e-6), 3),
    ("emergimg astronaut", _emergimg(2.2e-6, 1, 99.9), 1),
    ("interfere I-II, empty perc_value", _interfere(), 4),
    ("interfere I-III, V", _interfere(pv=99), 8),
    (
        "interfere IV (Fourier-Fresnel)",
        _interfere(pv=99, off="v", method="Fourier-Fresnel", extra="ref_wave_rad : 0.6945\n"),
        10,
    ),
    ("interfere V, intensity", _interfere(pv=99, extra="save_intensity : 1\n"), 1),
    ("wut doll", DOLL, 1),
    ("wut mermaid (empty img_flt)", MERMAID, 1),
]


def _quiet_parse(text, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return parse_config(text, **kw)


@pytest.mark.parametrize("case, text, count", SHAPES, ids=[s[0] for s in SHAPES])
def test_every_config_shape_loads_without_warning(tmp_path, case, text, count):
    p = tmp_path / "cfg.txt"
    p.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = load_config(p)
    assert c.extra["offaxisfilter"] in ("h", "v")
    if "perc_value : \n" in text:
        assert c.perc_value == 100  # not given: NRSH's default


def test_the_shapes_cover_the_53_loadable_configs():
    assert sum(count for _, _, count in SHAPES) + 3 == 56  # + the 3 print configs (RAYS)


def test_wut_keys_are_kept_as_nrsh_reads_them():
    c = _quiet_parse(DOLL)
    assert c.extra["dc_filter_type"] == "wut" and c.extra["dc_filter_size"] == (0.15,)
    assert c.extra["img_flt"] == "L"
    assert c.extra["shift_yx_r"] == (-6.6035018e-4, 77.407184e-6)
    assert c.ref_wave_rad == 1.06 and c.method == "fourier-fresnel"
    m = _quiet_parse(MERMAID)
    assert m.extra["img_flt"] == ""  # an empty string value is the empty string


def test_empty_numeric_value_is_not_given():
    c = _quiet_parse(BASE + "perc_value :\napod :\nbit_depth : \n")
    assert (c.perc_value, c.apod, c.bit_depth) == (100, False, 8)


def test_empty_mandatory_value_is_missing():
    with pytest.raises(ConfigError, match="'wlen' is missing"):
        parse_config("wlen :\npixel_pitch : 1e-6\nmethod : asm\n")


def test_first_of_duplicate_keys_wins():
    with pytest.warns(UserWarning, match=r"'perc_value' given again; the first value \(line 4\)"):
        c = parse_config(BASE + "perc_value : 97\nperc_value : 50\n")
    assert c.perc_value == 97


def test_substring_key_is_stored_under_its_short_name_and_unused():
    c = _quiet_parse(BASE + "shift_yx : 1, 2\npitch : 5e-6\n")
    assert c.extra == {"shift_yx": (1.0, 2.0), "pitch": (5e-6,)}
    assert c.pixel_pitch == (0.4e-6, 0.4e-6)


@pytest.mark.parametrize(
    "key",
    [
        "clip_min",
        "clip_max",
        "usagemode",
        "resize_fun",
        "targetres",
        "name_prefix",
        "outfolderpath",
        "direction",
        "recons_img_size",
        "cues",
        "dataset",
    ],
)
def test_run_options_and_foreign_keys_warn_as_nrsh_and_are_skipped(tmp_path, key):
    p = tmp_path / "cfg.txt"
    p.write_text(BASE + f"{key} : 1\n")
    with pytest.warns(UserWarning) as rec:
        c = load_config(p)
    msg = str(rec[0].message)
    assert f"cfg.txt:4: unknown key '{key}'" in msg
    assert f"Warning in nrsh: {key} is not a valid field name. Valid field names are: " in msg
    assert key not in c.extra


def test_print_method_rays_is_refused_with_one_line(tmp_path):
    p = tmp_path / "dices200k_bilevel.txt"
    p.write_text(
        "wlen : 660e-9, 532e-9, 460e-9\npixel_pitch : 0.24e-6\nmethod : RAYS\n"
        "hologramname : dices\nformat : bilevel\nsegmentsnum : 4\nsave_intensity : 1\n"
    )
    with pytest.raises(ConfigError) as err:
        load_config(p)
    assert err.value.field == "method" and err.value.line == 3
    assert "print" in str(err.value) and "\n" not in str(err.value)


def test_string_values_keep_their_case():
    c = _quiet_parse(BASE + "offaxisfilter : V\nimg_flt : r\n")
    assert (c.extra["offaxisfilter"], c.extra["img_flt"]) == ("V", "r")


def test_key_kinds_follow_nrsh13():
    assert all(key_kind(k) == "numeric" for k in NUMERIC_KEYS)
    assert all(key_kind(k) == "string" for k in STRING_KEYS)
    assert key_kind("offaxis") == "string" and key_kind("cues") is None


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.sampled_from([*NUMERIC_KEYS, *STRING_KEYS, "cues", "pitch", ""]),
            st.text(max_size=20),
        ),
        max_size=8,
    )
)
def test_fuzz_any_lines_give_a_config_or_a_config_error(lines):
    text = BASE + "\n".join(f"{k} : {v}" for k, v in lines)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            parse_config(text)
        except ConfigError as err:
            assert "\n" not in str(err) and err.field is not None or err.line is not None


@pytest.mark.parametrize("case, text, count", SHAPES, ids=[s[0] for s in SHAPES])
def test_every_shape_writes_back_equal(case, text, count):
    from hol2lfd_qt.io.nrsh_config import format_config

    c = _quiet_parse(text)
    assert _quiet_parse(format_config(c)) == c
