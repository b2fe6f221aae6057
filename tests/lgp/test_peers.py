"""Peers that accept and then misbehave byte by byte (issue 25, items 4, 5, 8): every
client ends with one line, exit 2 (or a failed probe for ``devices``), within its
timeout for the whole exchange. Hypothesis varies the bytes."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.bridge_events import BridgeEvents
from hol2lfd_qt.lgp.service import ServiceDisplay
from hol2lfd_qt.quilt import QuiltLayout, save_quilt

from .peers import Peer

#: Watchdog of one CLI run: a client that ignores its --timeout would hit this, not the
#: test's assertions; it is not a timing assertion.
WATCHDOG_S = 60
LAYOUT = QuiltLayout(4, 3, 40, 36, quilt_aspect=0.75)
FIXTURE_OK = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]


@pytest.fixture
def quilt(tmp_path):
    return save_quilt(tmp_path / "q_qs4x3a0.75.png", np.zeros((36, 40, 3), np.uint8), LAYOUT)


def cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hol2lfd_qt.cli", *argv],
        capture_output=True,
        text=True,
        timeout=WATCHDOG_S,
    )


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_a_bridge_answering_non_http_bytes_is_one_line(quilt, capsys):
    with Peer(("garbage", b"SSH-2.0-OpenSSH_9.6\r\n", True)) as peer:
        address = f"http://127.0.0.1:{peer.port}"
        assert main(["send", str(quilt), "--transport", "bridge", "--address", address]) == 2
    line = one_line(capsys.readouterr().err)
    assert "not HTTP" in line and "BadStatusLine" in line and "Traceback" not in line


TRICKLE = ("trickle", b"HTTP/1.1 200 OK\r\nX-Slow: " + b"a" * 64, 0.5)


@pytest.mark.parametrize("command", ["send", "devices"])
def test_a_bridge_trickling_bytes_is_cut_at_the_timeout(quilt, command):
    """One byte every 0.5 s never ends an HTTP head: only a deadline on the whole
    exchange ends the run (a per-read timeout never fires)."""
    with Peer(TRICKLE) as peer:
        address = f"http://127.0.0.1:{peer.port}"
        if command == "send":
            done = cli(
                "send", str(quilt), "--transport", "bridge", "--address", address, "--timeout", "2"
            )
            assert done.returncode == 2
            assert "timed out" in one_line(done.stderr)
        else:
            done = cli(
                "devices",
                "--json",
                "--bridge",
                address,
                "--address",
                "ipc:///tmp/h2l-none.ipc",
                "--drive-root",
                str(quilt.parent),
                "--timeout",
                "2",
            )
            assert done.returncode == 0, done.stderr
            assert f'"address": "{address}"' in done.stdout and "timed out" in done.stdout


def test_a_peer_that_never_speaks_ends_every_service_send(quilt):
    """Ten runs at once against a TCP peer that accepts and stays silent: each prints one
    line and exits 2 (once in five used to hang after printing)."""
    with Peer(("silent",)) as peer:
        argv = [
            sys.executable,
            "-m",
            "hol2lfd_qt.cli",
            "send",
            str(quilt),
            "--transport",
            "service",
            "--address",
            f"tcp://127.0.0.1:{peer.port}",
            "--timeout",
            "1",
        ]
        runs = [
            subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(10)
        ]
        results = [p.communicate(timeout=WATCHDOG_S) for p in runs]
    for proc, (_, err) in zip(runs, results, strict=True):
        assert proc.returncode == 2
        assert "did not complete the connection" in one_line(err)


@pytest.mark.parametrize("port", ["-1", "99999", "x"])
@pytest.mark.parametrize("flag", ["--bridge-port", "--events-port"])
def test_mock_device_port_out_of_range_is_one_error_exit_2(capsys, flag, port):
    with pytest.raises(SystemExit) as info:
        main(["mock-device", flag, port])
    assert info.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"argument {flag}: expected a port in 0..65535" in last and "Traceback" not in last


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["mock-device", "--no-bridge", "--address", "foo"], "expected ipc:///PATH"),
        (["mock-device", "--no-bridge", "--address", "tcp://127.0.0.1:x"], "port 'x'"),
        (
            ["send", "QUILT", "--transport", "service", "--address", "tcp://127.0.0.1:x"],
            "port 'x' is not a number",
        ),
        (["send", "QUILT", "--transport", "service", "--address", "tcp://:5"], "no host"),
        (
            ["send", "QUILT", "--transport", "bridge", "--address", "http://127.0.0.1:99999"],
            "Port out of range",
        ),
    ],
)
def test_address_errors_say_what_is_wrong(quilt, capsys, argv, expected):
    argv = [str(quilt) if a == "QUILT" else a for a in argv]
    assert main(argv) == 2
    line = one_line(capsys.readouterr().err)
    assert expected in line and not line.endswith("None")


# ---- Hypothesis: bytes at random from a peer ----------------------------------------

ANSWERS = st.one_of(
    st.binary(max_size=200),
    st.binary(max_size=200).map(lambda b: b"HTTP/1.1 200 OK\r\n" + b),
    st.binary(max_size=100).map(lambda b: b"HTTP/1.1 101 Switching Protocols\r\n\r\n" + b),
    st.binary(max_size=60).map(lambda b: b"\x00SP\x00\x00\x31\x00\x00" + b),
)
SCRIPTS = st.one_of(
    st.tuples(st.just("garbage"), ANSWERS, st.booleans()),
    st.tuples(st.just("trickle"), ANSWERS.filter(bool), st.just(0.05)),
    st.just(("silent",)),
)


@pytest.fixture(scope="module")
def peer():
    with Peer() as p:
        yield p


def _bridge_case(peer, script):
    peer.script = script
    try:
        BridgeDisplay(f"http://127.0.0.1:{peer.port}", timeout_s=0.2, events=False).close()
    except DeviceError as err:
        assert "\n" not in str(err)


def _events_case(peer, script):
    peer.script = script
    try:
        BridgeEvents(f"ws://127.0.0.1:{peer.port}/event_source", "o", timeout_s=0.2).close()
    except DeviceError as err:
        assert "\n" not in str(err)


def _service_case(peer, script):
    peer.script = script
    try:
        ServiceDisplay(f"tcp://127.0.0.1:{peer.port}", timeout_s=0.2).close()
    except DeviceError as err:
        assert "\n" not in str(err)


@settings(max_examples=80, deadline=None, suppress_health_check=FIXTURE_OK)
@given(script=SCRIPTS)
def test_fuzz_bridge_peer(peer, script):
    _bridge_case(peer, script)


@settings(max_examples=80, deadline=None, suppress_health_check=FIXTURE_OK)
@given(script=SCRIPTS)
def test_fuzz_event_stream_peer(peer, script):
    _events_case(peer, script)


@settings(max_examples=40, deadline=None, suppress_health_check=FIXTURE_OK)
@given(script=SCRIPTS)
def test_fuzz_service_peer(peer, script):
    _service_case(peer, script)


@pytest.mark.slow
@settings(max_examples=2_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(script=SCRIPTS)
def test_fuzz_bridge_peer_long(peer, script):
    _bridge_case(peer, script)


@pytest.mark.slow
@settings(max_examples=2_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(script=SCRIPTS)
def test_fuzz_event_stream_peer_long(peer, script):
    _events_case(peer, script)


@pytest.mark.slow
@settings(max_examples=1_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(script=SCRIPTS)
def test_fuzz_service_peer_long(peer, script):
    _service_case(peer, script)
