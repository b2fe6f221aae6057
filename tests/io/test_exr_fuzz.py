"""Hypothesis fuzzing of the EXR reading path: small valid pairs, mutated (bytes flipped,
header integers rewritten, files cut), must load or raise one HologramFileError naming
the file, with nothing of OpenEXR's printed beside it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from tests.io.mutations import apply, mutation

from hol2lfd_qt import Hologram
from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io.exr import read_pair, write_pair

_PAIRS: dict = {}


def pair_bytes(half: bool) -> tuple[bytes, bytes]:
    if half not in _PAIRS:
        import tempfile
        from pathlib import Path

        rng = np.random.default_rng(3)
        f = (rng.normal(size=(24, 20, 3)) + 1j * rng.normal(size=(24, 20, 3))).astype(np.complex64)
        h = Hologram(field=f, pitch=1e-6, wavelengths=(640e-9, 532e-9, 473e-9), name="fz")
        with tempfile.TemporaryDirectory() as tmp:
            r, i = write_pair(h, tmp, half=half)
            _PAIRS[half] = (Path(r).read_bytes(), Path(i).read_bytes())
    return _PAIRS[half]


CASE = st.tuples(st.booleans(), st.sampled_from(["real", "imag", "both"])).flatmap(
    lambda t: st.tuples(
        st.just(t), mutation(len(pair_bytes(t[0])[0])), mutation(len(pair_bytes(t[0])[1]))
    )
)


def _check(case, folder, capfd) -> str:
    (half, which), er, ei = case
    real, imag = pair_bytes(half)
    rp, ip = folder / "fz_real.exr", folder / "fz_imag.exr"
    rp.write_bytes(apply(real, er) if which in ("real", "both") else real)
    ip.write_bytes(apply(imag, ei) if which in ("imag", "both") else imag)
    capfd.readouterr()
    try:
        h = read_pair(rp, ip)
    except HologramFileError as err:
        msg = str(err)
        assert "\n" not in msg and (str(rp) in msg or str(ip) in msg)
        outcome = "refused"
    else:
        assert h.field.dtype == np.complex64 and np.all(np.abs(h.field.view(np.float32)) <= 1e20)
        outcome = "loaded"
    assert capfd.readouterr().err == ""
    return outcome


FUZZ = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@FUZZ
@given(case=CASE)
def test_fuzz_mutated_exr_pairs_load_or_give_one_clear_error(case, tmp_path, capfd):
    _check(case, tmp_path, capfd)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=list(HealthCheck))
@given(case=CASE)
def test_fuzz_slow_ten_thousand_exr_pairs(case, tmp_path, capfd):
    event(_check(case, tmp_path, capfd))  # --hypothesis-show-statistics: loaded/refused
