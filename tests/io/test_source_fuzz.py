"""Hypothesis fuzzing of every hologram-file parser behind open_source: small valid files
(.mat v7.3 by hdf5storage, .mat v5/v7 by scipy, .npy by numpy, BMP by Pillow), mutated
(bytes flipped, 32-bit integers rewritten, files cut), must load or raise one
HologramFileError naming the file, with nothing printed to stderr."""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import hdf5storage
import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, event, given, settings
from PIL import Image
from tests.io.mutations import apply, mutation

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io.source import open_source

_FILES: dict = {}
KINDS = ("mat73", "mat5", "mat7", "npy", "bmp")


def _field():
    rng = np.random.default_rng(4)
    return rng.normal(size=(12, 10, 3)) + 1j * rng.normal(size=(12, 10, 3))


def valid_bytes(kind: str) -> bytes:
    """A small valid hologram file of ``kind`` (made once)."""
    if kind not in _FILES:
        f = _field()
        with tempfile.TemporaryDirectory() as tmp:
            p = Path(tmp) / "v.mat"
            if kind == "mat73":
                cgh = {"Hol": f, "setup": {"pp": np.array([1e-6, 1e-6]), "wlen": np.array(6e-7)}}
                hdf5storage.savemat(str(p), {"CGH": cgh}, format="7.3", matlab_compatible=True)
            elif kind in ("mat5", "mat7"):
                scipy.io.savemat(p, {"u1": f, "pp": 2e-6}, do_compression=kind == "mat7")
            elif kind == "npy":
                buf = io.BytesIO()
                np.save(buf, f.astype(np.complex64))
                p.write_bytes(buf.getvalue())
            else:
                Image.fromarray((np.abs(f[:, :, 0]) * 60).astype(np.uint8)).save(p, format="BMP")
            _FILES[kind] = p.read_bytes()
    return _FILES[kind]


def case(kind: str):
    return mutation(len(valid_bytes(kind)), header=1200)


def _check(kind, edits, folder: Path, capfd) -> str:
    suffix = {"npy": ".npy", "bmp": ".bmp"}.get(kind, ".mat")
    p = folder / f"fz{suffix}"
    p.write_bytes(apply(valid_bytes(kind), edits))
    capfd.readouterr()
    try:
        holo = open_source(p).load()
    except HologramFileError as err:
        msg = str(err)
        assert "\n" not in msg and str(p) in msg, msg
        outcome = "refused"
    else:
        assert holo.field.ndim == 3 and holo.field.size > 0
        if holo.field.dtype.kind in "fc":
            assert np.isfinite(holo.field).all()
        outcome = "loaded"
    assert capfd.readouterr().err == ""
    return outcome


FUZZ = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@pytest.mark.parametrize("kind", KINDS)
def test_fuzz_mutated_hologram_files_load_or_give_one_clear_error(kind, tmp_path, capfd):
    @FUZZ
    @given(edits=case(kind))
    def run(edits):
        _check(kind, edits, tmp_path, capfd)

    run()


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_fuzz_slow_ten_thousand_per_loader(kind, tmp_path, capfd):
    @settings(max_examples=10_000, deadline=None, suppress_health_check=list(HealthCheck))
    @given(edits=case(kind))
    def run(edits):
        event(_check(kind, edits, tmp_path, capfd))

    run()
