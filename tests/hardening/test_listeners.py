"""Nothing listens beyond loopback by default: the Dask local cluster (threads and
processes, scheduler, workers, no dashboard), the local pool, and the mock devices.

Listening sockets are read with psutil (a dependency) for the process and its children;
only sockets that appeared during the run are judged, so other tests' leftovers do not
count.
"""

from __future__ import annotations

import ipaddress
import os
import signal
import subprocess
import sys
import time

import psutil
import pytest

from hol2lfd_qt.batch import job_from_dict, run_batch
from hol2lfd_qt.progress import drive

from .conftest import job_entry

GUARD_S = 120


def listening(pid: int | None = None) -> set[tuple[int, str, int]]:
    """(pid, ip, port) of every inet socket in LISTEN of ``pid`` and its descendants."""
    root = psutil.Process(pid or os.getpid())
    found = set()
    for p in [root, *root.children(recursive=True)]:
        try:
            conns = p.net_connections(kind="inet")
        except psutil.Error:
            continue
        for c in conns:
            if c.status == psutil.CONN_LISTEN:
                found.add((p.pid, c.laddr.ip, c.laddr.port))
    return found


def _not_loopback(socks) -> list:
    return [s for s in socks if not ipaddress.ip_address(s[1].split("%")[0]).is_loopback]


def _job(holo, tmp_path, name="j"):
    return job_from_dict(job_entry(holo, name), base_dir=tmp_path)


def _batch_listening(holo, tmp_path, *, stages=("job", "view"), **batch):
    """(report, sockets listening beyond those before) of a one-job batch run with
    ``batch``'s options, looked at on every event of ``stages`` (None: every event)."""
    before = listening()
    seen: set = set()

    def snapshot(ev):
        if stages is None or ev.stage in stages:
            seen.update(listening() - before)

    jobs = [_job(holo, tmp_path)]
    report = drive(run_batch(jobs, out_dir=tmp_path / "out", workers=1, **batch), snapshot)
    return report, seen


@pytest.mark.parametrize("processes", [False, True], ids=["threads", "processes"])
def test_dask_local_cluster_listens_on_loopback_only(holo, tmp_path, processes):
    report, seen = _batch_listening(holo, tmp_path, scheduler="local", processes=processes)
    assert report.ok, [j.reason for j in report.jobs]
    assert seen, "the cluster should have been listening while the job ran"
    assert not _not_loopback(seen), seen
    assert 8787 not in {port for _, _, port in seen}  # no dashboard unless asked


def test_local_pool_opens_no_listening_socket(holo, tmp_path):
    report, seen = _batch_listening(holo, tmp_path, stages=None)
    assert report.ok
    assert not seen, seen


def test_mock_service_and_bridge_listen_on_loopback_only():
    from hol2lfd_qt.lgp.mock import MockBridge, MockService

    before = listening()
    with MockService(address="tcp://127.0.0.1:0"), MockService(), MockBridge():
        opened = listening() - before
    assert opened, "the tcp service and the Bridge mock should listen"
    assert not _not_loopback(opened), opened


def test_mock_device_command_default_listens_on_loopback_only(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "hol2lfd_qt.cli", "mock-device"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        t0 = time.monotonic()
        socks: set = set()
        while not socks:  # the Bridge mock's HTTP port (the service: an ipc path)
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() - t0 < GUARD_S, "mock-device never listened"
            socks = listening(proc.pid)
            time.sleep(0.05)
        assert not _not_loopback(socks), socks
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=GUARD_S)


def test_the_bridge_mock_event_stream_listens_on_loopback_too():
    from hol2lfd_qt.lgp.mock import MockBridge

    before = listening()
    with MockBridge() as bridge:
        opened = listening() - before
    ports = {port for _, _, port in opened}
    assert int(bridge.events_address.split(":")[2].split("/")[0]) in ports
    assert len(opened) == 2 and not _not_loopback(opened), opened  # HTTP and event stream


@pytest.mark.parametrize(
    ("given", "meant"),
    [(":8797", "127.0.0.1:8797"), ("localhost:0", "localhost:0"), ("[::1]:5", "[::1]:5")],
)
def test_an_empty_dashboard_host_means_loopback(given, meant):
    from hol2lfd_qt.cli import build_parser

    assert build_parser().parse_args(["batch", "j.toml", "--dashboard", given]).dashboard == meant


@pytest.mark.parametrize("bad", ["8797", "host:", "host:99999", ": 1", "a b:1"])
def test_a_bad_dashboard_address_is_one_error(capsys, bad):
    from hol2lfd_qt.cli import main

    with pytest.raises(SystemExit) as info:
        main(["batch", "j.toml", "--dashboard", bad])
    assert info.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "argument --dashboard: expected HOST:PORT or :PORT" in last


def test_a_dashboard_on_an_empty_host_listens_on_loopback(holo, tmp_path):
    """``--dashboard :0`` (what ``:8797`` would be, on a free port): every socket the
    cluster opens, dashboard included, is on loopback."""
    from hol2lfd_qt.commands.batch import dashboard_address

    report, seen = _batch_listening(
        holo, tmp_path, scheduler="local", processes=False, dashboard=dashboard_address(":0")
    )
    assert report.ok and seen
    assert not _not_loopback(seen), seen
