"""Property-based fuzzing of the JSON and TOML records the program reads back: views.json
(sweep folders), CTC hologram files, the batch manifest, quilt sidecars, and ``.npy``
files at the byte level.

Each record is a real one (made by a sweep, a batch, ``save_quilt`` or shipped), mutated at
any depth by :mod:`tests.hardening.strategies` (values replaced by random ones or by the
same content as another type, keys deleted or added, values wrapped). Every input either
loads or raises the reader's domain error naming the file; the program's own records (the
manifest) never raise: a malformed entry is as if absent. ``make test`` runs a few hundred
examples in all; the ``slow`` variants 10,000 per loader
(``pytest -m slow tests/hardening/test_fuzz_records.py --hypothesis-show-statistics``).
"""

from __future__ import annotations

import contextlib
import io
import json
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.batch import load_job_file
from hol2lfd_qt.batch.manifest import MANIFEST_NAME, Manifest
from hol2lfd_qt.cli import main
from hol2lfd_qt.ctc.holograms import data_dir, load_hologram
from hol2lfd_qt.errors import Hol2LFDError, InputFileError
from hol2lfd_qt.io.readfile import load_npy
from hol2lfd_qt.io.views import ViewsFileError, load_views_json, read_views

from .conftest import job_entry, write_jobs
from .strategies import mutated, toml_ready

FAST = 60
SLOW = 10_000
_COMMON = dict(
    deadline=None,
    database=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
    ],
)


def _quiet_cli(argv) -> tuple[int, str]:
    err = io.StringIO()
    with (
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(io.StringIO()),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore")
        rc = main([str(a) for a in argv])
    return rc, err.getvalue()


def _names_the_file(err: BaseException, path: Path) -> None:
    text = str(err)
    assert str(path) in text or path.name in text, text
    assert "\n" not in text.strip()


# -- records made once per module -------------------------------------------------------------


@pytest.fixture(scope="module")
def sweep_folder(holo, tmp_path_factory):
    """A 2-view sweep folder (views.json and its PNGs) and its views.json document."""
    out = tmp_path_factory.mktemp("fuzz-views") / "s"
    rc, err = _quiet_cli(
        ["sweep", "--real", holo["real"], "--imag", holo["imag"]]
        + ["--config", holo["dir"] / "pts_000.txt", "--distance", holo["z"]]
        + ["--h-range", -5, 5, "--aperture", 4, "--cols", 2, "--rows", 1, "-o", out]
    )
    assert rc == 0, err
    return out, json.loads((out / "views.json").read_text())


@pytest.fixture(scope="module")
def batch_run(holo, tmp_path_factory):
    """A finished batch of two jobs: (out folder, jobs, manifest document)."""
    tmp = tmp_path_factory.mktemp("fuzz-manifest")
    jobs = write_jobs(tmp / "jobs.json", [job_entry(holo, "a"), job_entry(holo, "b")])
    rc, err = _quiet_cli(["batch", jobs, "-o", tmp / "out", "--workers", "1"])
    assert rc == 0, err
    doc = json.loads((tmp / "out" / MANIFEST_NAME).read_text())
    return tmp / "out", load_job_file(Path(jobs)), doc


@pytest.fixture(scope="module")
def jpeg_quilt(tmp_path_factory):
    """A JPEG quilt (no text chunk: its layout comes from the sidecar) and the sidecar."""
    from hol2lfd_qt.quilt.io import save_quilt, sidecar_path
    from hol2lfd_qt.quilt.layout import QuiltLayout

    d = tmp_path_factory.mktemp("fuzz-sidecar")
    lay = QuiltLayout(cols=2, rows=1, width=16, height=8)
    path = save_quilt(d / "q.jpg", np.zeros((8, 16, 3), np.uint8), lay, {"name": "z"})
    return path, json.loads(sidecar_path(path).read_text())


CTC_BASE = tomllib.loads((data_dir() / "biplane16k.toml").read_text(encoding="utf-8"))


# -- checks ---------------------------------------------------------------------------------


def _check_views(folder: Path, doc) -> None:
    p = folder / "views.json"
    p.write_text(json.dumps(doc), encoding="utf-8")
    for load in (load_views_json, lambda q: read_views(q.parent)):
        try:
            load(p)
        except ViewsFileError as err:
            _names_the_file(err, p)


def _check_ctc(tmp: Path, doc) -> None:
    try:
        text = tomli_w.dumps(toml_ready(doc))
    except (TypeError, ValueError):
        return
    p = tmp / "h.toml"
    p.write_text(text, encoding="utf-8")
    try:
        load_hologram(p)
    except Hol2LFDError as err:
        _names_the_file(err, p)


def _check_manifest(out: Path, jobs, doc) -> None:
    (out / MANIFEST_NAME).write_text(json.dumps(doc), encoding="utf-8")
    m = Manifest.load(out)  # never raises: a bad entry is as if absent
    for job in jobs:
        inputs = {"real": "0" * 64, "imag": "0" * 64}
        current, why = m.status(job, inputs)
        assert isinstance(current, bool) and isinstance(why, str)
        assert all(isinstance(f, str) and ".." not in f.split("/") for f in m.owned(job.name))


def _check_sidecar(quilt: Path, doc) -> None:
    from hol2lfd_qt.quilt.io import quilt_layout_of, sidecar_path

    side = sidecar_path(quilt)
    side.write_text(json.dumps(doc), encoding="utf-8")
    try:
        quilt_layout_of(quilt)
    except Hol2LFDError as err:
        _names_the_file(err, quilt if quilt.name in str(err) else side)


@st.composite
def npy_edits(draw):
    """A valid .npy (dtype, shape drawn) with 0-3 byte edits, a cut or an insertion."""
    dtype = draw(st.sampled_from(["<f4", "<f8", "<c8", "<u2", "|u1", ">i4", "|b1"]))
    shape = tuple(draw(st.lists(st.integers(0, 5), max_size=3)))
    buf = io.BytesIO()
    np.save(buf, np.zeros(shape, dtype))
    b = bytearray(buf.getvalue())
    for _ in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["flip", "cut", "insert", "header"]))
        if kind == "cut" and b:
            b = b[: draw(st.integers(0, len(b) - 1))]
        elif kind == "insert":
            i = draw(st.integers(0, len(b)))
            b[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif kind == "header" and len(b) > 10:
            i = draw(st.integers(8, min(len(b) - 1, 127)))
            b[i] = draw(st.sampled_from(b"{}()[]',:0123456789 <>|fciub\n"))
        elif b:
            b[draw(st.integers(0, len(b) - 1))] ^= 1 << draw(st.integers(0, 7))
    return bytes(b)


def _check_npy(tmp: Path, data: bytes) -> None:
    p = tmp / "x.npy"
    p.write_bytes(data)
    try:
        a = load_npy(p)
    except InputFileError as err:
        _names_the_file(err, p)
        assert "pickled" not in str(err)
        return
    assert isinstance(a, np.ndarray) and a.dtype != object


def _field_npz_bytes() -> bytes:
    buf = io.BytesIO()
    field = np.zeros((2, 3), np.complex128)
    np.savez(buf, theta=np.zeros(2), phi=np.zeros(3), field=field, lmax=1, wavelength_m=6e-7, radius_m=1e-3)  # fmt: skip
    return buf.getvalue()


@st.composite
def npz_edits(draw):
    """The npz of a spherical field with 1-3 bytes flipped or a cut."""
    b = bytearray(_field_npz_bytes())
    if draw(st.booleans()):
        b = b[: draw(st.integers(0, len(b) - 1))]
    for _ in range(draw(st.integers(1, 3))):
        if b:
            b[draw(st.integers(0, len(b) - 1))] ^= 1 << draw(st.integers(0, 7))
    return bytes(b)


def _check_field_npz(tmp: Path, data: bytes) -> None:
    from hol2lfd_qt.errors import SHTError
    from hol2lfd_qt.sht.decode import load_field_npz

    p = tmp / "f.npz"
    p.write_bytes(data)
    try:
        load_field_npz(p)
    except SHTError as err:
        _names_the_file(err, p)


# -- properties ----------------------------------------------------------------------------


@settings(max_examples=FAST, **_COMMON)
@given(data=st.data())
def test_fuzz_views_json(sweep_folder, data):
    folder, base = sweep_folder
    _check_views(folder, data.draw(mutated(base)))


@settings(max_examples=FAST, **_COMMON)
@given(doc=mutated(CTC_BASE))
def test_fuzz_ctc_hologram_files(tmp_path_factory, doc):
    _check_ctc(tmp_path_factory.getbasetemp(), doc)


@settings(max_examples=FAST, **_COMMON)
@given(data=st.data())
def test_fuzz_batch_manifest(batch_run, data):
    out, jobs, base = batch_run
    _check_manifest(out, jobs, data.draw(mutated(base)))


@settings(max_examples=FAST, **_COMMON)
@given(data=st.data())
def test_fuzz_quilt_sidecar(jpeg_quilt, data):
    quilt, base = jpeg_quilt
    _check_sidecar(quilt, data.draw(mutated(base)))


@settings(max_examples=FAST, **_COMMON)
@given(data=npy_edits())
def test_fuzz_npy(tmp_path_factory, data):
    _check_npy(tmp_path_factory.getbasetemp(), data)


@settings(max_examples=30, **_COMMON)
@given(data=st.data())
def test_fuzz_views_json_through_the_quilt_command(sweep_folder, tmp_path_factory, data):
    folder, base = sweep_folder
    (folder / "views.json").write_text(json.dumps(data.draw(mutated(base))), encoding="utf-8")
    out = tmp_path_factory.mktemp("fq") / "q.png"
    rc, err = _quiet_cli(["quilt", folder, "--cols", 2, "--rows", 1, "-o", out])
    if rc != 0:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert rc == 2 and len(lines) == 1, (rc, err)
        assert "internal error" not in err and "Traceback" not in err


def test_a_manifest_entry_pointing_outside_the_folder_is_ignored(batch_run):
    out, jobs, base = batch_run
    doc = json.loads(json.dumps(base))
    doc["jobs"]["a"]["outputs"][0]["file"] = "a/../../outside.txt"
    _check_manifest(out, jobs, doc)
    assert "a" not in Manifest.load(out).jobs and "b" in Manifest.load(out).jobs


@settings(max_examples=FAST, **_COMMON)
@given(data=npz_edits())
def test_fuzz_spherical_field_npz(tmp_path_factory, data):
    _check_field_npz(tmp_path_factory.getbasetemp(), data)


# -- slow: 10,000 per loader ----------------------------------------------------------------


@pytest.mark.slow
@settings(max_examples=SLOW, **_COMMON)
@given(data=st.data())
def test_fuzz_views_json_slow(sweep_folder, data):
    folder, base = sweep_folder
    _check_views(folder, data.draw(mutated(base)))


@pytest.mark.slow
@settings(max_examples=SLOW, **_COMMON)
@given(doc=mutated(CTC_BASE))
def test_fuzz_ctc_hologram_files_slow(tmp_path_factory, doc):
    _check_ctc(tmp_path_factory.getbasetemp(), doc)


@pytest.mark.slow
@settings(max_examples=SLOW, **_COMMON)
@given(data=st.data())
def test_fuzz_batch_manifest_slow(batch_run, data):
    out, jobs, base = batch_run
    _check_manifest(out, jobs, data.draw(mutated(base)))


@pytest.mark.slow
@settings(max_examples=SLOW, **_COMMON)
@given(data=st.data())
def test_fuzz_quilt_sidecar_slow(jpeg_quilt, data):
    quilt, base = jpeg_quilt
    _check_sidecar(quilt, data.draw(mutated(base)))


@pytest.mark.slow
@settings(max_examples=SLOW, **_COMMON)
@given(data=npy_edits())
def test_fuzz_npy_slow(tmp_path_factory, data):
    _check_npy(tmp_path_factory.getbasetemp(), data)


@pytest.mark.slow
@settings(max_examples=SLOW, **_COMMON)
@given(data=npz_edits())
def test_fuzz_spherical_field_npz_slow(tmp_path_factory, data):
    _check_field_npz(tmp_path_factory.getbasetemp(), data)


# -- cases the slow run found ------------------------------------------------------------


def test_found_an_unknown_key_with_a_newline(tmp_path):
    doc = json.loads(json.dumps(CTC_BASE))
    doc["config"]["\n"] = 1
    _check_ctc(tmp_path, doc)


@pytest.mark.parametrize("offset", [6, 7, 8, 9])
def test_found_zip_flag_and_method_bits(tmp_path, offset):
    """Bits of a member's flags (encrypted) or method (unsupported) flipped: zipfile raises
    RuntimeError / NotImplementedError."""
    b = bytearray(_field_npz_bytes())
    b[offset] ^= 0x01 if offset in (6, 7) else 0x0F  # local header: flags at 6, method at 8
    _check_field_npz(tmp_path, bytes(b))


def test_found_an_integer_beyond_float_range(tmp_path):
    """``wlen = 10**400`` (TOML integers are unbounded): math.isfinite raised OverflowError."""
    doc = json.loads(json.dumps(CTC_BASE))
    doc["config"]["wlen"] = 10**400
    p = tmp_path / "h.toml"
    p.write_text(tomli_w.dumps(doc), encoding="utf-8")
    with pytest.raises(Hol2LFDError, match="config.wlen"):
        load_hologram(p)
