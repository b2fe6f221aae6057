"""NRSH config parsing and writing, as NRSH 13 does it."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from hol2lfd_qt.errors import ConfigError
from hol2lfd_qt.io.nrsh_config import (
    NRSHConfig,
    format_config,
    load_config,
    parse_config,
    save_config,
)

ROOT = Path(__file__).resolve().parents[2]
DICES = ROOT / "configs" / "bcom" / "dices4k_000.txt"


def test_dices4k_config_has_the_nrsh_values():
    c = load_config(DICES)
    assert c.wlen == (640e-9, 532e-9, 473e-9)
    assert c.pixel_pitch == (0.4e-6, 0.4e-6)
    assert c.method == "asm"
    assert (c.zero_pad, c.apod, c.perc_clip, c.hist_stretch) == (True, True, True, True)
    assert c.perc_value == 97
    assert (c.save_as_mat, c.show, c.save_as_image) == (False, True, True)
    assert c.bit_depth == 16
    assert c.save_intensity is False
    assert c.name == "dices4k_000"


def test_dices4k_config_writes_back_equal(tmp_path):
    c = load_config(DICES)
    out = save_config(c, tmp_path / "dices4k_000.txt")
    assert load_config(out) == c


def test_defaults_follow_nrsh13():
    c = parse_config("wlen: 532e-9\npixel_pitch: 1e-6\nmethod: ASM\n")
    assert (c.apod, c.zero_pad, c.perc_clip, c.hist_stretch, c.save_intensity) == (False,) * 5
    assert c.perc_value == 100 and c.bit_depth == 8
    assert c.save_as_image is True and c.show is False and c.save_as_mat is False
    assert c.reffronorm_values == (1.0,)


def test_whitespace_comments_case_and_lists():
    text = """
    # a comment
      WLEN :  640e-9 ,532e-9,  473e-9
    Pixel_Pitch : 0.4e-6, 0.5e-6

    mEtHoD : fresnel
    perc_value : 9 8
    """
    # "9 8" has whitespace inside one number: NRSH removes it -> 98 (not a list: one token each side
    # is a number, so this is the space-separated-list case and must be rejected).
    with pytest.raises(ConfigError, match="space-separated list"):
        parse_config(text)
    c = parse_config(text.replace("9 8", "98"))
    assert c.wlen == (640e-9, 532e-9, 473e-9)
    assert c.pixel_pitch == (0.4e-6, 0.5e-6)
    assert c.method == "fresnel"
    assert c.perc_value == 98


def test_space_separated_wavelengths_are_rejected_with_the_field(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("wlen : 640e-9 532e-9 473e-9\npixel_pitch : 1e-6\nmethod : asm\n")
    with pytest.raises(ConfigError) as err:
        load_config(p)
    assert err.value.field == "wlen" and err.value.line == 1
    assert "bad.txt:1" in str(err.value) and "comma-separated" in str(err.value)


@pytest.mark.parametrize("missing", ["wlen", "pixel_pitch", "method"])
def test_missing_mandatory_key_names_the_file(tmp_path, missing):
    lines = {"wlen": "wlen : 5e-7", "pixel_pitch": "pixel_pitch : 1e-6", "method": "method : asm"}
    p = tmp_path / "cfg.txt"
    p.write_text("\n".join(v for k, v in lines.items() if k != missing))
    with pytest.raises(ConfigError, match=rf"cfg.txt.*'{missing}' is missing"):
        load_config(p)


def test_unknown_key_warns_with_file_and_line(tmp_path):
    p = tmp_path / "cfg.txt"
    p.write_text("wlen : 5e-7\npixel_pitch : 1e-6\nmethod : asm\nfrobnicate : 3\n")
    with pytest.warns(UserWarning, match=r"cfg.txt:4: unknown key 'frobnicate'"):
        c = load_config(p)
    assert c.method == "asm"


def test_known_extra_keys_are_kept_without_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = parse_config("wlen:5e-7\npixel_pitch:1e-6\nmethod:asm\ndc_filter_type:0\n")
    assert c.extra == {"dc_filter_type": (0.0,)}
    assert parse_config(format_config(c)) == c


@pytest.mark.parametrize(
    "line, field",
    [
        ("method : holography", "method"),
        ("bit_depth : 12", "bit_depth"),
        ("perc_value : 120", "perc_value"),
        ("apod : 2", "apod"),
        ("pixel_pitch : 1e-6, 1e-6, 1e-6", "pixel_pitch"),
        ("wlen : 5e-7, abc", "wlen"),
    ],
)
def test_bad_values_name_the_field(line, field):
    base = {"wlen": "wlen : 5e-7", "pixel_pitch": "pixel_pitch : 1e-6", "method": "method : asm"}
    base[line.split(":")[0].strip()] = line
    with pytest.raises(ConfigError) as err:
        parse_config("\n".join(base.values()))
    assert err.value.field == field


def test_line_without_colon_is_an_error_with_line_number():
    with pytest.raises(ConfigError, match=":2"):
        parse_config("wlen : 5e-7\nthis line is broken\n", path="x.txt")


def test_fourier_fresnel_needs_reference_radius():
    with pytest.raises(ConfigError, match="ref_wave_rad"):
        parse_config("wlen:5e-7\npixel_pitch:1e-6\nmethod:fourier-fresnel\n")
    c = parse_config("wlen:5e-7\npixel_pitch:1e-6\nmethod:Fourier-Fresnel\nref_wave_rad:0.1\n")
    assert c.ref_wave_rad == 0.1


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "absent.txt")


def test_overrides_replace_file_values():
    c = NRSHConfig(wlen=(5e-7,), pixel_pitch=(1e-6, 1e-6))
    assert c.with_overrides(perc_value=97.0).perc_value == 97.0
    with pytest.raises(ConfigError, match="perc_value"):
        c.with_overrides(perc_value=-1.0)
