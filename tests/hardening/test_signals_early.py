"""A SIGINT or SIGTERM at any moment from the process's start ends with one line and 130.

The CLI installs its handlers first thing in ``main`` (before the command modules and
numpy are imported). These tests send a signal after a delay that Hypothesis picks, counted
from the moment the process was started (so it often lands in the imports, the parser,
the reading of the input, the run itself or the interpreter's exit), and check the end:
status 130 and a last line saying the run was cancelled or interrupted, or status 0 when
the process had ended before the signal; never a traceback, never a silent death (143,
-15).

A signal can still arrive before the interpreter has run a line of ours (its own start
up, a few tens of milliseconds): then what happens is Python's, not the program's. Such
a case is recognised from ``/proc/<pid>/status`` (SIGTERM neither caught nor ignored yet
when the signal was sent) and only checked for ending (no hang).

A few examples run in ``make test``; the ``slow`` variant runs many more.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt import cli

from .conftest import job_entry, sweep_args, write_jobs

#: A guard against a hung run (not a timing assertion).
GUARD_S = 300
SIGNALS = [signal.SIGINT, signal.SIGTERM]


def _sweep_args(holo, out: Path) -> list[str]:
    return sweep_args(holo, out, "--cols", "4", "--rows", "2")


def _batch_args(holo, tmp: Path) -> list[str]:
    jobs = write_jobs(tmp / "jobs.json", [job_entry(holo, f"j{i}") for i in range(2)])
    return ["batch", jobs, "-o", str(tmp / "out"), "--workers", "1"]


def _handled(pid: int) -> bool | None:
    """Whether the process catches or ignores SIGTERM now (our handler is installed);
    None when it has ended."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    masks = {k: int(v, 16) for k, v in (ln.split(":\t") for ln in text.splitlines() if ":\t" in ln) if k in ("SigCgt", "SigIgn")}  # fmt: skip
    bit = 1 << (signal.SIGTERM - 1)
    return bool((masks.get("SigCgt", 0) | masks.get("SigIgn", 0)) & bit)


def _signal_at(args: list[str], cwd: Path, delay_s: float, sig: int, group: bool):
    """Start the CLI, send ``sig`` ``delay_s`` after the start; (handled, rc, stdout,
    stderr).

    ``handled`` is None when the run was over before the signal was sent.
    """
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "HOL2LFD_FFT_WORKERS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "hol2lfd_qt.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )
    t0 = time.monotonic()
    while time.monotonic() - t0 < delay_s and proc.poll() is None:
        time.sleep(0.005)
    handled = _handled(proc.pid) if proc.poll() is None else None
    if handled is not None:
        try:
            if group:
                os.killpg(proc.pid, sig)
            else:
                proc.send_signal(sig)
        except ProcessLookupError:
            handled = None
    try:
        out, err = proc.communicate(timeout=GUARD_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"still running {GUARD_S} s after a signal at {delay_s:.3f} s")
    return handled, proc.returncode, out, err


def _check_end(handled, rc: int, out: str, err: str, delay_s: float) -> None:
    where = f"signal at {delay_s:.3f} s: rc {rc}, stdout {out[-500:]!r}, stderr {err[-1500:]!r}"
    if handled is False:  # before the interpreter ran our main: only "it ended" is ours
        return
    assert "Traceback" not in err, where
    if handled is None or rc == 0:  # ended before the signal, or finished before it was seen
        assert rc == 0, where
        return
    assert rc == 130, where
    # the last line on stderr, or the summary on stdout (batch: the signal after its
    # last event: "batch: ... N cancelled ...")
    last = (err.strip() or out.strip() or "(nothing)").splitlines()[-1]
    assert "cancel" in last or "interrupted" in last, where


#: Delays from the start: half within the first quarter second (imports, the parser),
#: the rest up to past the end of a run on the 128² fixture.
_delays = st.one_of(st.floats(0.0, 0.25), st.floats(0.0, 1.5))
_fast = settings(
    max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
_slow = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _sweep_case(holo, tmp_path_factory, delay_s, sig, group):
    tmp = tmp_path_factory.mktemp("sig-sweep")
    _check_end(*_signal_at(_sweep_args(holo, tmp / "s"), tmp, delay_s, sig, group), delay_s)


def _batch_case(holo, tmp_path_factory, delay_s, sig, group):
    tmp = tmp_path_factory.mktemp("sig-batch")
    _check_end(*_signal_at(_batch_args(holo, tmp), tmp, delay_s, sig, group), delay_s)


@_fast
@given(delay_s=_delays, sig=st.sampled_from(SIGNALS), group=st.booleans())
def test_sweep_signal_at_any_moment(holo, tmp_path_factory, delay_s, sig, group):
    _sweep_case(holo, tmp_path_factory, delay_s, sig, group)


@_fast
@given(delay_s=_delays, sig=st.sampled_from(SIGNALS), group=st.booleans())
def test_batch_signal_at_any_moment(holo, tmp_path_factory, delay_s, sig, group):
    _batch_case(holo, tmp_path_factory, delay_s, sig, group)


@pytest.mark.slow
@_slow
@given(delay_s=_delays, sig=st.sampled_from(SIGNALS), group=st.booleans())
def test_sweep_signal_at_any_moment_many(holo, tmp_path_factory, delay_s, sig, group):
    _sweep_case(holo, tmp_path_factory, delay_s, sig, group)


@pytest.mark.slow
@_slow
@given(delay_s=_delays, sig=st.sampled_from(SIGNALS), group=st.booleans())
def test_batch_signal_at_any_moment_many(holo, tmp_path_factory, delay_s, sig, group):
    _batch_case(holo, tmp_path_factory, delay_s, sig, group)


# -- the order in main, without a race -----------------------------------------------------


@pytest.mark.parametrize("sig", SIGNALS, ids=["sigint", "sigterm"])
def test_handlers_are_installed_before_the_commands_are_imported(monkeypatch, capsys, sig):
    seen = {}

    def build_parser():  # the first heavy step of main: the signal arrives during it
        seen["handler"] = signal.getsignal(sig)
        signal.raise_signal(sig)
        raise AssertionError("the handler did not interrupt the parser's construction")

    monkeypatch.setattr(cli, "build_parser", build_parser)
    before = signal.getsignal(sig)
    assert cli.main(["info", "x"]) == 130
    assert getattr(seen["handler"], "__self__", None).__class__ is cli.SignalCancel
    assert capsys.readouterr().err == "hol2lfd: interrupted\n"
    assert signal.getsignal(sig) is before  # called with argv: the caller's handler is back


def test_the_cli_module_imports_nothing_heavy():
    code = "import sys, hol2lfd_qt.cli; print(sorted(m for m in sys.modules if m.startswith(('hol2lfd', 'numpy'))))"  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['hol2lfd_qt', 'hol2lfd_qt.cli']"
