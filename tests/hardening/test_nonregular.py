"""Non-regular files given to every reader and every CLI file argument.

Issue 25 item 3: ``hol2lfd info R.exr I.exr --config /dev/zero`` read for ever (and grew
by hundreds of MB/s), a FIFO with no writer blocked. Every reader of a user's file now
refuses what is not a regular file before reading from it (io/readfile.py): a FIFO, a
character device (``/dev/zero``, ``/dev/null``), a directory, a socket, and symbolic links
to them. Hypothesis picks (reader or command, kind of file); each case must end at once
(an interval timer turns a block into a failure) with the reader's domain error naming the
file, and through the CLI with one line on stderr and exit status 2.

The quilt image and its sidecar (``quilt/io.py``), the display calibration
(``lgp/calibration.py``) and the CTC's quantised files (``ctc/quantise.py``) are covered
too.
"""

from __future__ import annotations

import contextlib
import io
import os
import resource
import shutil
import signal
import socket
import tempfile
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import FileRefusedError, Hol2LFDError

#: How long one case may take before it counts as blocked (a guard, not a timing check).
GUARD_S = 20
KINDS = ["fifo", "dir", "socket", "dev-zero-link", "dev-null-link", "fifo-link", "dir-link"]
_DIR = Path(tempfile.mkdtemp(prefix="hol2lfd-odd-"))
_SOCKETS: list[socket.socket] = []


@pytest.fixture(autouse=True, scope="module")
def _close_odd_files():
    """The bound sockets closed and the odd files' folder removed after this module."""
    yield
    while _SOCKETS:
        _SOCKETS.pop().close()
    shutil.rmtree(_DIR, ignore_errors=True)


def odd_file(kind: str, name: str) -> Path:
    """A non-regular file of ``kind`` called ``name`` (a fresh folder per call)."""
    d = Path(tempfile.mkdtemp(dir=_DIR))
    p = d / name
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "dir":
        p.mkdir()
    elif kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(p))  # bound, never accepting: a reader would wait on it
        _SOCKETS.append(s)
    elif kind == "dev-zero-link":
        p.symlink_to("/dev/zero")
    elif kind == "dev-null-link":
        p.symlink_to("/dev/null")
    elif kind == "fifo-link":
        os.mkfifo(d / "pipe")
        p.symlink_to(d / "pipe")
    elif kind == "dir-link":
        (d / "folder").mkdir()
        p.symlink_to(d / "folder")
    return p


@contextlib.contextmanager
def guard(what: str):
    """Fail (instead of hanging, or filling the memory) when the block takes more than
    :data:`GUARD_S` or more than :data:`GUARD_BYTES` of new address space (a reader of
    ``/dev/zero`` without a limit grows until the machine kills it)."""

    def ring(signum, frame):
        raise TimeoutError(f"{what}: still reading after {GUARD_S} s (it blocks)")

    old = signal.signal(signal.SIGALRM, ring)
    old_as = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (_vm_bytes() + GUARD_BYTES, old_as[1]))
    signal.setitimer(signal.ITIMER_REAL, GUARD_S)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        resource.setrlimit(resource.RLIMIT_AS, old_as)


#: New address space one case may take (a guard).
GUARD_BYTES = 2 * 2**30


def _vm_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
    return 0


# -- the readers ----------------------------------------------------------------------------

#: A quilt file name (2 x 1 views); its sidecar is ``QUILT + ".json"``.
QUILT = "q_qs2x1a0.75.png"


def quilt_beside(sidecar: Path) -> Path:
    """A plain PNG quilt (no text chunk: its sidecar is read) beside ``sidecar``."""
    from PIL import Image

    q = sidecar.with_name(sidecar.name.removesuffix(".json"))
    Image.new("RGB", (84, 56)).save(q)
    return q


def _readers(holo) -> dict:
    """name -> (file name, call(path), error types accepted, quiet: returns instead)."""
    from hol2lfd_qt.app.outputs import RECORD, owned_files
    from hol2lfd_qt.app.presets import load_preset
    from hol2lfd_qt.app.presets import sha256_file as preset_sha
    from hol2lfd_qt.batch import load_job_file
    from hol2lfd_qt.batch.manifest import MANIFEST_NAME, Manifest
    from hol2lfd_qt.ctc.files import load_field
    from hol2lfd_qt.ctc.holograms import load_hologram
    from hol2lfd_qt.ctc.quantise import load_quantised
    from hol2lfd_qt.io.exr import read_exr_info
    from hol2lfd_qt.io.nrsh_config import load_config
    from hol2lfd_qt.io.png import read_png
    from hol2lfd_qt.io.readfile import load_npy, read_limited
    from hol2lfd_qt.io.views import load_views_json, read_views
    from hol2lfd_qt.io.views import sha256_file as views_sha
    from hol2lfd_qt.lgp.calibration import Calibration
    from hol2lfd_qt.quilt.io import load_quilt
    from hol2lfd_qt.sht.decode import load_field_npz
    from hol2lfd_qt.sht.objects import load_points_csv

    cfg = load_config(holo["dir"] / "pts_000.txt")
    return {
        "quilt-image": (QUILT, load_quilt, ()),
        "quilt-sidecar": (QUILT + ".json", lambda p: load_quilt(quilt_beside(p)), ()),
        "calibration": ("visual.json", Calibration.from_visual_json, ()),
        "quantised": ("q.npz", load_quantised, ()),
        "read_limited": ("x.bin", lambda p: read_limited(p, limit=100), ()),
        "nrsh-config": ("c.txt", load_config, ()),
        "preset": ("p.toml", load_preset, ()),
        "job-file-json": ("j.json", load_job_file, ()),
        "job-file-toml": ("j.toml", load_job_file, ()),
        "views.json": ("views.json", load_views_json, ()),
        "views-folder": ("views.json", lambda p: read_views(p.parent), ()),
        "ctc-hologram": ("h.toml", load_hologram, ()),
        "npy": ("a.npy", load_npy, ()),
        "png": ("v.png", read_png, ()),
        "exr": ("r.exr", read_exr_info, ()),
        "points-csv": ("pts.csv", load_points_csv, ()),
        "field-npz": ("f.npz", load_field_npz, ()),
        "ctc-npy": ("h.npy", lambda p: load_field(p, cfg), ()),
        "ctc-mat": ("h.mat", lambda p: load_field(p, cfg), ()),
        "sha256-preset": ("d.exr", preset_sha, ()),
        "sha256-views": ("d.png", views_sha, ()),
        # the program's own records: a bad one is no record (never an error, never a block)
        "manifest": (MANIFEST_NAME, lambda p: Manifest.load(p.parent), "quiet"),
        "record": (RECORD, lambda p: owned_files(p.parent), "quiet"),
    }


@pytest.fixture(scope="module")
def readers(holo):
    return _readers(holo)


def _check_reader(readers, name: str, kind: str) -> None:
    fname, call, mode = readers[name]
    p = odd_file(kind, fname)
    with guard(f"{name} on a {kind}"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if mode == "quiet":
            call(p)  # returns (an empty manifest, no record)
            return
        with pytest.raises((Hol2LFDError, OSError)) as info:
            call(p)
    err = info.value
    assert isinstance(err, Hol2LFDError), f"{name} on a {kind}: {type(err).__name__}: {err}"
    assert p.name in str(err), str(err)
    assert "\n" not in str(err)


_NAMES = [
    *("quilt-image", "quilt-sidecar", "calibration", "quantised"),
    *("read_limited", "nrsh-config", "preset", "job-file-json", "job-file-toml"),
    *("views.json", "views-folder", "ctc-hologram", "npy", "png", "exr", "points-csv"),
    *("field-npz", "ctc-npy", "ctc-mat", "sha256-preset", "sha256-views", "manifest"),
    "record",
]
_COMMON = dict(
    deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


@settings(max_examples=150, **_COMMON)
@given(name=st.sampled_from(_NAMES), kind=st.sampled_from(KINDS))
def test_every_reader_refuses_non_regular_files(readers, name, kind):
    _check_reader(readers, name, kind)


def test_the_reader_list_is_complete(readers):
    assert sorted(readers) == sorted(_NAMES)


@pytest.mark.parametrize("kind", KINDS)
def test_read_limited_names_the_kind(kind):
    from hol2lfd_qt.io.readfile import read_limited

    p = odd_file(kind, "f.txt")
    with guard(kind), pytest.raises(FileRefusedError) as info:
        read_limited(p, limit=10, what="config")
    words = {"fifo": "FIFO", "dir": "directory", "socket": "socket", "dev-zero-link": "character device", "dev-null-link": "character device", "fifo-link": "FIFO", "dir-link": "directory"}  # fmt: skip
    assert str(info.value) == f"{p}: config is a {words[kind]}{' (named pipe)' if 'FIFO' in words[kind] else ''}, not a regular file"  # fmt: skip
    assert isinstance(info.value, OSError)  # readers that turned OSError into their error


# -- the CLI --------------------------------------------------------------------------------


def _cli(argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        with guard(" ".join(map(str, argv))), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rc = main([str(a) for a in argv])
    return rc, err.getvalue()


def _commands(holo, tmp: Path) -> dict:
    """name -> (odd file name, argv with the odd file as ``{}``)."""
    r, i, c, z = holo["real"], holo["imag"], holo["dir"] / "pts_000.txt", holo["z"]
    sweep = ["--distance", z, "--aperture", 4, "--cols", 2, "--rows", 1, "--h-range", -5, 5]
    quilt = quilt_beside(tmp / (QUILT + ".json"))
    return {
        "interleave-quilt": (
            QUILT,
            ["interleave", "{}", "--calibration", "mock", "-o", tmp / "n.png"],
        ),
        "interleave-sidecar": (
            QUILT + ".json",
            ["interleave", "{quilt}", "--calibration", "mock", "-o", tmp / "n2.png"],
        ),  # fmt: skip
        "interleave-calibration": (
            "visual.json",
            ["interleave", quilt, "--calibration", "{}", "-o", tmp / "n3.png"],
        ),  # fmt: skip
        "info-config": ("c.txt", ["info", r, i, "--config", "{}"]),
        "info-real": ("r.exr", ["info", "{}", i]),
        "info-imag": ("i.exr", ["info", r, "{}"]),
        "presets-show": ("p.toml", ["presets", "show", "{}"]),
        "batch-json": ("j.json", ["batch", "{}", "--dry-run"]),
        "batch-toml": ("j.toml", ["batch", "{}", "--dry-run"]),
        "render-preset": ("p.toml", ["render", "--preset", "{}", "-o", tmp / "v.png"]),
        "render-config": (
            "c.txt",
            ["render", "--real", r, "--imag", i, "--config", "{}", *sweep[:4], "-o", tmp / "w.png"],
        ),  # fmt: skip
        "sweep-config": (
            "c.txt",
            ["sweep", "--real", r, "--imag", i, "--config", "{}", *sweep, "-o", tmp / "s"],
        ),  # fmt: skip
        "sweep-real": (
            "r.exr",
            ["sweep", "--real", "{}", "--imag", i, "--config", c, *sweep, "-o", tmp / "s2"],
        ),  # fmt: skip
        "focus-config": ("c.txt", ["focus", r, i, "--config", "{}", "--z-range", z / 2, z * 2]),
        "ctc-show": ("h.toml", ["ctc", "show", "{}"]),
        "ctc-quantise": (
            "h.npy",
            ["ctc", "quantise", "{}", "--preset", "biplane16k", "-o", tmp / "q.npz"],
        ),  # fmt: skip
        "sht-field": (
            "pts.csv",
            ["sht", "field", "{}", "--wavelength", 6e-7, "--radius", 1e-3, "-o", tmp / "f.npz"],
        ),  # fmt: skip
    }


_CMDS = [
    *("interleave-quilt", "interleave-sidecar", "interleave-calibration"),
    *("info-config", "info-real", "info-imag", "presets-show", "batch-json", "batch-toml"),
    *("render-preset", "render-config", "sweep-config", "sweep-real", "focus-config"),
    *("ctc-show", "ctc-quantise", "sht-field"),
]


@pytest.fixture(scope="module")
def commands(holo, tmp_path_factory):
    return _commands(holo, tmp_path_factory.mktemp("odd-cli"))


def _check_command(commands, name: str, kind: str) -> None:
    fname, argv = commands[name]
    p = odd_file(kind, fname)
    rc, err = _cli([p if a == "{}" else quilt_beside(p) if a == "{quilt}" else a for a in argv])
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1, (name, kind, rc, err)
    assert "internal error" not in err and "Traceback" not in err
    assert p.name in err, err


@settings(max_examples=60, **_COMMON)
@given(name=st.sampled_from(_CMDS), kind=st.sampled_from(KINDS))
def test_every_cli_file_argument_refuses_non_regular_files(commands, name, kind):
    _check_command(commands, name, kind)


def test_the_command_list_is_complete(commands):
    assert sorted(commands) == sorted(_CMDS)


@pytest.mark.parametrize("target", ["/dev/zero", "/dev/urandom"])
def test_info_config_from_a_device_ends_at_once(holo, target):
    """The case of the issue, with the device itself (not a link to it)."""
    rc, err = _cli(["info", holo["real"], holo["imag"], "--config", target])
    assert (rc, err) == (2, f"hol2lfd info: error: {target}: config is a character device, not a regular file\n")  # fmt: skip


@pytest.mark.slow
@settings(max_examples=2_000, **_COMMON)
@given(
    which=st.one_of(
        st.tuples(st.just("reader"), st.sampled_from(_NAMES)),
        st.tuples(st.just("cli"), st.sampled_from(_CMDS)),
    ),
    kind=st.sampled_from(KINDS),
)
def test_non_regular_files_slow(readers, commands, which, kind):
    if which[0] == "reader":
        _check_reader(readers, which[1], kind)
    else:
        _check_command(commands, which[1], kind)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", ["quilt-image", "quilt-sidecar", "calibration", "quantised"])
def test_the_quilt_calibration_and_quantised_readers_refuse_every_kind(readers, name, kind):
    _check_reader(readers, name, kind)


@pytest.mark.parametrize("kind", ["fifo", "dev-zero-link"])
@pytest.mark.parametrize(
    "name", ["interleave-quilt", "interleave-sidecar", "interleave-calibration"]
)
def test_a_fifo_or_dev_zero_quilt_sidecar_or_calibration_is_one_line(commands, name, kind):
    _check_command(commands, name, kind)
