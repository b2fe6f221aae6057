"""SIGINT and SIGTERM during ``hol2lfd sweep`` and ``hol2lfd batch``: a clean cancel.

Each test starts the CLI in a subprocess (its own session, so a signal can go to the whole
process group as Ctrl-C does), waits for a point of the run by polling the file system (no
fixed sleeps), sends the signal, and checks: exit status 130, no traceback, the output
folder either as it was or complete (never partial or mixed), no ``.part`` file or staging
folder left, and no process of the run still alive (pool workers, resource tracker).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from hol2lfd_qt.app.outputs import files_under
from hol2lfd_qt.io.atomic import write_bytes

from .conftest import job_entry, sweep_args, write_jobs

#: A guard against a hung run (not a timing assertion): how long a poll may wait.
GUARD_S = 300


def _start(args, tmp_path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "HOL2LFD_FFT_WORKERS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "hol2lfd_qt.cli", *args],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )


def _wait_for(pred, proc, what: str) -> None:
    """Poll ``pred()`` until true; fail if the process ends first or the guard runs out."""
    t0 = time.monotonic()
    while not pred():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the run ended (rc {proc.returncode}) before {what}: {err[-2000:]}")
        if time.monotonic() - t0 > GUARD_S:
            proc.kill()
            pytest.fail(f"no {what} after {GUARD_S} s")
        time.sleep(0.02)


def _family(proc) -> list[psutil.Process]:
    try:
        return psutil.Process(proc.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _finish(proc, family) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=GUARD_S)
    _, alive = psutil.wait_procs(family, timeout=60)
    alive = [p for p in alive if _is_live(p)]
    assert not alive, f"processes left behind: {[(p.pid, p.name()) for p in alive]}"
    return proc.returncode, out, err


def _is_live(p: psutil.Process) -> bool:
    try:
        return p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _send(proc, sig, *, group: bool) -> None:
    if group:
        os.killpg(os.getpgid(proc.pid), sig)
    else:
        proc.send_signal(sig)


def _leftovers(root: Path) -> list[str]:
    hidden = [str(p) for p in root.rglob("*") if ".partial-" in p.name or ".old-" in p.name]
    parts = [str(p) for p in root.rglob("*.part*")]
    return hidden + parts


def _no_traceback(err: str) -> None:
    assert "Traceback" not in err and "Error:" not in err.replace("error:", ""), err


# -- sweep ------------------------------------------------------------------------------------


def _sweep_args(holo, out, cols=8, rows=6):
    return sweep_args(holo, out, "--cols", str(cols), "--rows", str(rows), "--quilt")


@pytest.mark.parametrize(
    ("sig", "group"),
    [(signal.SIGINT, False), (signal.SIGTERM, False), (signal.SIGINT, True)],
    ids=["sigint", "sigterm", "sigint-group"],
)
def test_sweep_cancelled_leaves_the_previous_result(holo, tmp_path, sig, group):
    out = tmp_path / "s"
    first = subprocess.run(
        [sys.executable, "-m", "hol2lfd_qt.cli", *_sweep_args(holo, out, cols=2, rows=1)],
        capture_output=True,
        text=True,
    )
    assert first.returncode == 0, first.stderr
    before = {p: (out / p).read_bytes() for p in files_under(out)}
    proc = _start(_sweep_args(holo, out), tmp_path)
    _wait_for(lambda: any(".s.partial-" in p.name for p in tmp_path.iterdir()), proc, "staging")
    family = _family(proc)
    _send(proc, sig, group=group)
    rc, _, err = _finish(proc, family)
    if rc == 0:  # it finished before the signal was seen: then the result is complete
        assert len(json.loads((out / "views.json").read_text())["views"]) == 48
    else:
        assert rc == 130, err
        assert "cancelled" in err and "left as it was" in err
        assert {p: (out / p).read_bytes() for p in files_under(out)} == before
    _no_traceback(err)
    assert not _leftovers(tmp_path)


# -- batch ------------------------------------------------------------------------------------


def _batch(holo, tmp_path, n_jobs=6):
    jobs = write_jobs(
        tmp_path / "jobs.json",
        [
            job_entry(holo, f"j{i}", cols=4, rows=3, h_range_deg=[-10.0 + i, 10.0])
            for i in range(n_jobs)
        ],
    )
    return ["batch", jobs, "-o", str(tmp_path / "out"), "--workers", "2"]


def _first_job_done(out: Path):
    return lambda: (
        out.is_dir() and any(p.is_dir() and not p.name.startswith(".") for p in out.iterdir())
    )


def _check_batch_folders(out: Path, report: dict | None) -> None:
    for d in (p for p in out.iterdir() if p.is_dir()):
        names = files_under(d)
        assert any("_qs4x3" in n for n in names), f"{d.name} is incomplete: {sorted(names)}"
        assert len([n for n in names if n.endswith(".png") and "_qs" not in n]) == 12
    if report is not None:
        states = {j["name"]: j["state"] for j in report["jobs"]}
        for name, state in states.items():
            assert (out / name).is_dir() == (state in ("rendered", "skipped")), (name, state)


@pytest.mark.parametrize(
    ("sig", "group"),
    [
        (signal.SIGINT, False),
        (signal.SIGTERM, False),
        (signal.SIGINT, True),
        (signal.SIGTERM, True),
    ],
    ids=["sigint", "sigterm", "sigint-group", "sigterm-group"],
)
def test_batch_cancel_reports_what_finished(holo, tmp_path, sig, group):
    out = tmp_path / "out"
    proc = _start(_batch(holo, tmp_path), tmp_path)
    _wait_for(_first_job_done(out), proc, "a finished job")
    family = _family(proc)
    assert family, "the pool's workers should be running"
    _send(proc, sig, group=group)
    rc, stdout, err = _finish(proc, family)
    assert rc == 130, err
    _no_traceback(err)
    assert "cancelling" in err
    report = json.loads((out / "batch-report.json").read_text())
    states = [j["state"] for j in report["jobs"]]
    assert "rendered" in states and "cancelled" in states, states
    assert set(states) <= {"rendered", "cancelled"}, states
    assert "cancelled in" in stdout
    _check_batch_folders(out, report)
    assert not _leftovers(tmp_path)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_dask_local_batch_cancel_to_the_group(holo, tmp_path, sig):
    """Ctrl-C (or SIGTERM) to the whole group with ``--scheduler local``: the Dask worker
    processes ignore SIGINT (the parent cancels), or die by SIGTERM; either way the batch
    ends, reports, and leaves no staging folder and no process."""
    out = tmp_path / "out"
    proc = _start([*_batch(holo, tmp_path), "--scheduler", "local"], tmp_path)
    _wait_for(_first_job_done(out), proc, "a finished job")
    family = _family(proc)
    _send(proc, sig, group=True)
    rc, _, err = _finish(proc, family)
    assert rc == 130, err
    _no_traceback(err)
    report = json.loads((out / "batch-report.json").read_text())
    states = {j["name"]: j["state"] for j in report["jobs"]}
    assert set(states.values()) <= {"rendered", "cancelled"}, states
    # A worker killed by SIGTERM after installing a job's folder but before reporting it
    # leaves a complete folder that the report calls cancelled (the next run renders it
    # again, as its own files): every folder is complete, every rendered job has one.
    _check_batch_folders(out, None)
    assert all((out / n).is_dir() for n, st in states.items() if st == "rendered"), states
    if sig == signal.SIGINT:  # the workers ignore it: the report is exact
        _check_batch_folders(out, report)
        assert "rendered" in states.values(), states
    assert not _leftovers(tmp_path)


def test_batch_second_signal_stops_at_once(holo, tmp_path):
    out = tmp_path / "out"
    proc = _start(_batch(holo, tmp_path), tmp_path)
    _wait_for(_first_job_done(out), proc, "a finished job")
    family = _family(proc)
    proc.send_signal(signal.SIGINT)
    proc.send_signal(signal.SIGINT)
    rc, _, err = _finish(proc, family)
    assert rc == 130, err
    _no_traceback(err)
    _check_batch_folders(out, None)
    assert not _leftovers(tmp_path)


def test_batch_killed_parent_leaves_no_worker(holo, tmp_path):
    """SIGKILL of the batch process: its workers get SIGTERM from the kernel and stop."""
    out = tmp_path / "out"
    proc = _start(_batch(holo, tmp_path), tmp_path)
    _wait_for(_first_job_done(out), proc, "a finished job")
    family = _family(proc)
    proc.kill()
    proc.communicate(timeout=GUARD_S)
    _, alive = psutil.wait_procs(family, timeout=120)
    assert not [p for p in alive if _is_live(p)]
    # whatever it left is tidied by the next run, which renders the rest
    rerun = subprocess.run(
        [sys.executable, "-m", "hol2lfd_qt.cli", *_batch(holo, tmp_path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert rerun.returncode == 0, rerun.stderr
    _check_batch_folders(out, json.loads((out / "batch-report.json").read_text()))
    assert not _leftovers(tmp_path)


# -- atomic writes ------------------------------------------------------------------------------


def test_stale_part_of_a_killed_writer_is_removed_by_the_next_write(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    stale = tmp_path / f".q.{dead}-abc123.part.png"
    stale.write_bytes(b"half")
    mine = tmp_path / f".q.{os.getpid()}-zzz.part.png"  # a live writer's: kept
    mine.write_bytes(b"in progress")
    write_bytes(tmp_path / "q.png", b"done")
    assert not stale.exists() and mine.exists()
    assert (tmp_path / "q.png").read_bytes() == b"done"
