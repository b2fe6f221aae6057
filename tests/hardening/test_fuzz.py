"""Property-based fuzzing of the document loaders: presets, job files, NRSH configs.

Every input, however malformed, either loads or raises the loader's domain error
(``PresetError`` for presets and job files, ``ConfigError`` for configs) whose message
names the file; through the CLI it is one line on stderr and exit status 2. A few hundred
examples per loader run in ``make test``; the ``slow`` variants run 10,000 each
(``pytest -m slow tests/hardening/test_fuzz.py --hypothesis-show-statistics``).

The known cases of issue 15 (item 6) and the parser hang (item 1) are pinned below the
properties.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import tempfile
import warnings
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.app.presets import load_preset, preset_to_dict
from hol2lfd_qt.batch import load_job_file
from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import ConfigError, PresetError
from hol2lfd_qt.io.nrsh_config import load_config, parse_config
from hol2lfd_qt.paths import presets_dir

from .strategies import KEYS as _KEYS
from .strategies import WORDS as _WORDS
from .strategies import edited_text, mutated
from .strategies import toml_ready as _toml_ready

FAST = 300
SLOW = 10_000
_DIR = Path(tempfile.mkdtemp(prefix="hol2lfd-fuzz-"))
_COMMON = dict(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)

# -- strategies: tests/hardening/strategies.py --------------------------------------------


def _config_path() -> str:
    return str((presets_dir() / "../configs/demo/demo2048.txt").resolve())


def _base_preset() -> dict:
    d = preset_to_dict(load_preset("demo"))
    d["config"]["file"] = _config_path()
    return d


BASE_PRESET = _base_preset()
BASE_JOBS = {
    "format": 1,
    "jobs": [
        {
            "name": "a",
            "real": "a_real.exr",
            "imag": "a_imag.exr",
            "config": {"file": _config_path(), "perc_value": 98},
            "sweep": {"distance_m": 0.0017, "cols": 4, "rows": 2, "h_range_deg": [-10, 10]},
            "quilt": {"width": 1680, "height": 1120},
        },
        {"name": "b", "preset": "dices4k", "data_dir": str(_DIR), "sweep": {"cols": 8}},
    ],
}
BASE_CONFIG = (Path(_config_path())).read_text() + "reffronorm : 1, 1, 1\nref_wave_rad : 0\n"


# -- the loaders under test ---------------------------------------------------------------


def _write(name: str, data) -> Path:
    p = _DIR / name
    if isinstance(data, bytes):
        p.write_bytes(data)
    else:
        p.write_text(data, encoding="utf-8", errors="surrogatepass")
    return p


def _expect_loads_or(err_type, load, path: Path):
    """``load(path)``: a result, or ``err_type`` naming the file; nothing else escapes."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        try:
            return load(path)
        except err_type as err:
            text = str(err)
            assert str(path) in text or path.name in text, text
            assert "\n" not in text.strip() or len(text) < 20_000
            return err


def _toml_text(doc: dict) -> str | None:
    try:
        return tomli_w.dumps(_toml_ready(doc))
    except (TypeError, ValueError):  # e.g. an integer TOML cannot hold
        return None


def _check_preset_doc(doc: dict) -> None:
    text = _toml_text(doc)
    if text is not None:
        _expect_loads_or(PresetError, load_preset, _write("p.toml", text))


def _check_job_doc(doc: dict) -> None:
    text = json.dumps(doc)  # NaN / Infinity included: JSON refuses them
    _expect_loads_or(PresetError, load_job_file, _write("j.json", text))
    text = _toml_text(doc)
    if text is not None:
        _expect_loads_or(PresetError, load_job_file, _write("j.toml", text))


def _check_config_text(text: str) -> None:
    p = _write("c.txt", text.encode("utf-8", "surrogatepass"))
    _expect_loads_or(ConfigError, load_config, p)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with contextlib.suppress(ConfigError):
            parse_config(text)


_CONFIG_LINES = st.lists(
    st.one_of(
        st.builds(
            lambda k, sep, v: f"{k}{sep}{v}",
            st.sampled_from(_KEYS) | st.text(max_size=10),
            st.sampled_from([" : ", ":", " :", " = ", ""]),
            st.one_of(
                st.text(max_size=30),
                st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6).map(
                    lambda xs: st_join(xs, ", ")
                ),
                st.lists(st.integers(-(10**30), 10**30), max_size=20).map(
                    lambda xs: st_join(xs, " ") + " x"
                ),
                _WORDS,
            ),
        ),
        st.text(max_size=40),
        st.just("# comment"),
    ),
    max_size=20,
).map("\n".join)


def st_join(xs, sep: str) -> str:
    return sep.join(repr(x) if isinstance(x, float) else str(x) for x in xs)


# -- properties ---------------------------------------------------------------------------


def _fuzz_settings(n: int):
    return settings(max_examples=n, **_COMMON)


@_fuzz_settings(FAST)
@given(mutated(BASE_PRESET))
def test_fuzz_preset_documents(doc):
    _check_preset_doc(doc)


@_fuzz_settings(FAST)
@given(edited_text(tomli_w.dumps(BASE_PRESET)))
def test_fuzz_preset_text(text):
    _expect_loads_or(PresetError, load_preset, _write("pt.toml", text))


@_fuzz_settings(FAST)
@given(st.binary(max_size=300))
def test_fuzz_preset_bytes(data):
    _expect_loads_or(
        PresetError, load_preset, _write("pb.toml", tomli_w.dumps(BASE_PRESET).encode() + data)
    )


@_fuzz_settings(FAST)
@given(mutated(BASE_JOBS))
def test_fuzz_job_documents(doc):
    _check_job_doc(doc)


@_fuzz_settings(FAST)
@given(edited_text(json.dumps(BASE_JOBS)))
def test_fuzz_job_text(text):
    _expect_loads_or(PresetError, load_job_file, _write("jt.json", text))


@_fuzz_settings(FAST)
@given(_CONFIG_LINES)
def test_fuzz_config_lines(text):
    _check_config_text(text)


@_fuzz_settings(FAST)
@given(edited_text(BASE_CONFIG))
def test_fuzz_config_text(text):
    _check_config_text(text)


@pytest.mark.slow
@_fuzz_settings(SLOW)
@given(mutated(BASE_PRESET) | edited_text(tomli_w.dumps(BASE_PRESET)))
def test_fuzz_preset_slow(doc):
    if isinstance(doc, dict):
        _check_preset_doc(doc)
    else:
        _expect_loads_or(PresetError, load_preset, _write("pt.toml", doc))


@pytest.mark.slow
@_fuzz_settings(SLOW)
@given(mutated(BASE_JOBS) | edited_text(json.dumps(BASE_JOBS)))
def test_fuzz_job_slow(doc):
    if isinstance(doc, dict):
        _check_job_doc(doc)
    else:
        _expect_loads_or(PresetError, load_job_file, _write("jt.json", doc))


@pytest.mark.slow
@_fuzz_settings(SLOW)
@given(_CONFIG_LINES | edited_text(BASE_CONFIG))
def test_fuzz_config_slow(text):
    _check_config_text(text)


# -- the CLI: one line, exit 2 --------------------------------------------------------------


def _cli(argv) -> tuple[int, str]:
    err = io.StringIO()
    with (
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(io.StringIO()),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore", UserWarning)
        rc = main(argv)
    return rc, err.getvalue()


def _one_line_exit_2(rc: int, err: str) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip() and "warning" not in ln.lower()]
    assert rc == 2 and len(lines) == 1, (rc, err)
    assert "Traceback" not in err and "internal error" not in err


@settings(max_examples=60, **_COMMON)
@given(mutated(BASE_PRESET))
def test_fuzz_cli_presets_show(doc):
    text = _toml_text(doc)
    if text is None:
        return
    p = _write("cli.toml", text)
    rc, err = _cli(["presets", "show", str(p)])
    if rc != 0:
        _one_line_exit_2(rc, err)


@settings(max_examples=60, **_COMMON)
@given(mutated(BASE_JOBS))
def test_fuzz_cli_batch_dry_run(doc):
    p = _write("cli.json", json.dumps(doc))
    rc, err = _cli(["batch", str(p), "--dry-run", "-o", str(_DIR / "out")])
    if rc != 0:
        _one_line_exit_2(rc, err)


# -- the known cases (issue 15, items 1 and 6) ------------------------------------------------


def _preset_text(**replace) -> str:
    d = copy.deepcopy(BASE_PRESET)
    for dotted, value in replace.items():
        *head, last = dotted.split("__")
        t = d
        for k in head:
            t = t.setdefault(k, {})
        t[last] = value
    return tomli_w.dumps(d)


PRESET_CASES = {
    "non-utf8": tomli_w.dumps(BASE_PRESET).encode() + b"\n# \xff\xfe\n",
    "file-list": _preset_text(config__file=["x.txt"]),
    "cols-inf": _preset_text(sweep__cols=math.inf),
    "cols-8x": _preset_text(sweep__cols="8x"),
    "wlen-a": _preset_text(config__wlen=["a"]),
    "aperture-list": _preset_text(sweep__aperture_deg=[1, 2]),
    "nested-1200": tomli_w.dumps(BASE_PRESET) + "x = " + "[" * 1200 + "]" * 1200 + "\n",
    "long-name": _preset_text(name="x" * 5000),
    "real-5": _preset_text(real=5, imag=6),
}


@pytest.mark.parametrize("case", sorted(PRESET_CASES))
def test_known_bad_presets(case):
    p = _write(f"known-{case}.toml", PRESET_CASES[case])
    with pytest.raises(PresetError) as info:
        load_preset(p)
    assert str(p) in str(info.value)
    _one_line_exit_2(*_cli(["presets", "show", str(p)]))


def test_known_over_long_preset_name():
    with pytest.raises(PresetError):
        load_preset("x" * 5000)
    _one_line_exit_2(*_cli(["presets", "show", "x" * 5000]))


def _job(**entry) -> dict:
    d = copy.deepcopy(BASE_JOBS)
    d["jobs"][0].update(entry)
    return d


JOB_CASES = {
    "file-list": json.dumps(_job(config={"file": ["x.txt"]})),
    "cols-inf": json.dumps(_job(sweep={"cols": math.inf})),  # JSON's Infinity
    "cols-8x": json.dumps(_job(sweep={"cols": "8x"})),
    "wlen-a": json.dumps(_job(config={"file": _config_path(), "wlen": ["a"]})),
    "aperture-list": json.dumps(_job(sweep={"aperture_deg": [1, 2]})),
    "real-5": json.dumps(_job(real=5)),
    "json-100000-deep": '{"format": 1, "jobs": ' + "[" * 100_000 + "]" * 100_000 + "}",
    "long-preset-name": json.dumps(_job(preset="x" * 100_000)),
    "long-preset-name-300": json.dumps({"format": 1, "jobs": [{"preset": "y" * 300}]}),
}


@pytest.mark.parametrize("case", sorted(JOB_CASES))
def test_known_bad_job_files(case):
    p = _write(f"known-{case}.json", JOB_CASES[case])
    with pytest.raises(PresetError) as info:
        load_job_file(p)
    assert str(p) in str(info.value)
    _one_line_exit_2(*_cli(["batch", str(p), "--dry-run"]))


def test_known_bad_job_files_non_utf8_and_toml_nesting():
    p = _write("known-nonutf8.toml", b'format = 1\n[[job]]\npreset = "demo"\nname = "\xff"\n')
    with pytest.raises(PresetError, match="UTF-8"):
        load_job_file(p)
    p = _write("known-deep.toml", "format = 1\nx = " + "[" * 1200 + "]" * 1200 + "\n")
    with pytest.raises(PresetError, match="nested deeper"):
        load_job_file(p)


@pytest.mark.parametrize("n", [9, 12, 14, 64, 800, 10_000])
def test_space_separated_number_line_is_refused_without_hanging(n):
    """``reffronorm : 1000 1000 ... x`` once took seconds (exponential backtracking);
    the scanner is linear: even a 10,000-number line is refused at once."""
    text = Path(_config_path()).read_text() + "reffronorm : " + " ".join(["1000"] * n) + " x\n"
    with pytest.raises(ConfigError, match="reffronorm|line of"):
        parse_config(text, path="c.txt")


def test_reffronorm_needs_one_value_per_wavelength():
    with pytest.raises(ConfigError, match="reffronorm"):
        parse_config(Path(_config_path()).read_text() + "reffronorm : 1, 1\n", path="c.txt")
