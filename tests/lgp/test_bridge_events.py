"""Our Bridge client on Bridge's event stream (the mock's): casts confirmed by "New Item
Playing", loading progress, displays plugged in and out, and what happens without it."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.bridge_events import BridgeEvents, events_url_for, parse_event
from hol2lfd_qt.lgp.mock import MockBridge
from hol2lfd_qt.lgp.mock.events import event_frame
from hol2lfd_qt.lgp.models import get_model, models
from hol2lfd_qt.quilt import QuiltLayout, save_quilt

LAYOUT = QuiltLayout(4, 3, 40, 36, quilt_aspect=0.75)


@pytest.fixture
def quilt(tmp_path):
    return save_quilt(tmp_path / "q_qs4x3a0.75.png", np.zeros((36, 40, 3), np.uint8), LAYOUT)


def test_a_cast_is_confirmed_by_new_item_playing(quilt):
    with MockBridge() as mock, BridgeDisplay(mock.address, events=mock.events_address) as lkg:
        assert lkg.events is not None and lkg.events_error == ""
        lkg.show(quilt)
        first = lkg.shown
        lkg.show(quilt)
        assert first.fields["playlist_name"] != lkg.shown.fields["playlist_name"]
        assert lkg.shown.fields == {
            "message": f"playing {quilt.resolve()}",
            "index": 0,
            "playlist_name": lkg.playlist,
            "tag": "",
        }
        assert lkg.shown.orchestration == lkg.orchestration == mock.token
        assert mock.events.subscriptions == [lkg.orchestration]


def test_progress_is_reported_while_bridge_loads_a_large_quilt(tmp_path):
    """A 3.5 MB quilt: the mock reports one update per MiB, as fractions rising to 1."""
    rng = np.random.default_rng(3)
    big = QuiltLayout(4, 5, 1200, 1000, quilt_aspect=0.75)
    pixels = rng.integers(0, 256, (1000, 1200, 3), dtype=np.uint8)  # incompressible
    path = save_quilt(tmp_path / "big_qs4x5a0.75.png", pixels, big)
    steps = path.stat().st_size >> 20
    assert steps >= 3
    seen = []
    with MockBridge() as mock, BridgeDisplay(mock.address, events=mock.events_address) as lkg:
        lkg.show(path, progress=seen.append)
    assert seen == [0.0, *[(i + 1) / steps for i in range(steps)], 1.0]


def test_a_cast_bridge_never_reports_playing_times_out_with_one_line(quilt, capsys):
    with MockBridge() as mock:
        mock.silence.add("New Item Playing")
        argv = ["send", str(quilt), "--transport", "bridge", "--address", mock.address]
        argv += ["--events", mock.events_address, "--timeout", "0.5"]
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "reported no 'New Item Playing' for playlist" in err[0]
        assert "play_playlist" in mock.endpoints


def test_send_says_the_cast_is_shown(quilt, capsys):
    with MockBridge() as mock:
        argv = ["send", str(quilt), "--transport", "bridge", "--address", mock.address]
        assert main([*argv, "--events", mock.events_address]) == 0
        out = capsys.readouterr().out
        name = mock.playing
    assert f"shown: Bridge reports playlist {name} entry 0 playing" in out
    assert "Bridge loading the quilt: 100%" in out


def test_without_the_event_stream_casts_are_sent_unconfirmed(quilt, capsys):
    with MockBridge(events=False) as mock:
        lkg = BridgeDisplay(mock.address, events=f"ws://{mock.address[7:]}/event_source")
        with lkg:  # the HTTP port answers the upgrade with a 404
            assert lkg.events is None and "refused the upgrade" in lkg.events_error
            lkg.show(quilt)
            assert lkg.shown is None and mock.playing == lkg.playlist
        argv = ["send", str(quilt), "--transport", "bridge", "--address", mock.address]
        assert main([*argv, "--events", "ws://127.0.0.1:9/event_source"]) == 0
    err = capsys.readouterr().err
    assert "note: not confirmed by Bridge (Bridge event stream ws://127.0.0.1:9" in err


def test_another_bridges_stream_leaves_the_cast_unconfirmed_not_failed(quilt):
    """A stream that reports nothing of our orchestration (another Bridge's, as a mock's
    on a machine where a real Bridge holds port 9724) does not fail the cast."""
    with MockBridge() as ours, MockBridge() as theirs:
        with BridgeDisplay(ours.address, events=theirs.events_address) as lkg:
            assert lkg.events is not None
            lkg.show(quilt)
            assert lkg.shown is None and "reported nothing of this cast" in lkg.events_error
            assert ours.playing == lkg.playlist


def test_displays_plugged_in_and_out_are_reported():
    changes = []
    got_both = threading.Event()

    def listener(connected, event):
        changes.append((connected, event.fields.get("hw_long_name"), event.fields["head_index"]))
        if len(changes) == 2:
            got_both.set()

    with (
        MockBridge(model="go") as mock,
        BridgeDisplay(mock.address, events=mock.events_address) as lkg,
    ):
        assert lkg.on_display_change(listener) is not None
        mock.unplug()
        assert lkg.events.wait_for(lambda e: e.name == "Monitor Disconnect", timeout_s=10)
        with pytest.raises(DeviceError, match="no Looking Glass"):
            lkg.info()
        mock.plug()
        assert got_both.wait(10)
        assert lkg.info().model == "go"
    assert changes == [(False, None, 0), (True, "Go", 0)]


def test_iterate_yields_events_in_order_and_ends_when_the_stream_closes(quilt):
    with MockBridge() as mock, BridgeDisplay(mock.address, events=mock.events_address) as lkg:
        stream = lkg.events.iterate(timeout_s=10)
        lkg.show(quilt)
        names = [next(stream).name for _ in range(8)]
        mock.events.stop()  # Bridge goes away
        assert list(stream) == [] and not lkg.events.alive
        assert lkg.events.error
    assert names == [
        "Playlist Instance",
        "Playlist Insert",
        "Sync/Play Playlist",
        "Progress Start",
        "Progress Update",
        "Progress Completion",
        "New Item Playing",
        "Sync/Play Playlist Complete",
    ]


def test_events_of_other_orchestrations_are_dropped():
    with MockBridge() as mock:
        events = BridgeEvents(mock.events_address, mock.token, timeout_s=5)
        try:
            assert events.wait_for(lambda e: False, timeout_s=0.01) is None
            mock.events.emit("Playlist Instance", "someone-else", name="theirs")
            mock.events.emit("Monitor Connect", "", head_index=1)
            mock.events.emit("Playlist Instance", mock.token, name="ours")
            last = events.wait_for(lambda e: e.fields.get("name") == "ours", timeout_s=10)
            assert [e.name for e in events.history] == ["Monitor Connect", "Playlist Instance"]
            assert last.seq == 1
        finally:
            events.close()


def test_the_default_stream_is_bridges_port_beside_the_bridge():
    assert events_url_for("http://localhost:33334") == "ws://localhost:9724/event_source"
    assert events_url_for("http://[::1]:5") == "ws://[::1]:9724/event_source"


def test_the_mock_serves_bridges_fixed_port_when_asked(quilt):
    mock = MockBridge(events_port=9724)
    try:
        mock.start()
    except DeviceError as err:  # taken on this machine: the refusal says so in one line
        assert "9724" in str(err) and "\n" not in str(err)
        return
    try:
        with BridgeDisplay(mock.address) as lkg:  # the default: port 9724 beside it
            assert mock.events_address == "ws://127.0.0.1:9724/event_source"
            lkg.show(quilt)
            assert lkg.shown is not None
    finally:
        mock.stop()


# ---- event frames with values of the wrong type -------------------------------------

ATOMS = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=6))
VALUES = st.recursive(
    ATOMS,
    lambda v: st.lists(v, max_size=3) | st.dictionaries(st.text(max_size=5), v, max_size=3),
    max_leaves=12,
)
NODES = st.fixed_dictionaries({"name": st.text(max_size=5), "type": VALUES, "value": VALUES})
FIELDS = st.dictionaries(
    st.sampled_from(["index", "playlist_name", "progress", "tag", "head_index", "event"]),
    st.one_of(NODES, VALUES),
    max_size=4,
)
FRAMES = st.one_of(
    st.binary(max_size=200),
    VALUES.map(json.dumps),
    st.tuples(st.sampled_from(["New Item Playing", "Progress Update"]), FIELDS).map(
        lambda t: json.dumps(
            {**event_frame(t[0], "o", {}), "payload": {"value": {**t[1], "event": {"value": t[0]}}}}
        )
    ),
    st.fixed_dictionaries(
        {"payload": st.one_of(VALUES, st.fixed_dictionaries({"value": VALUES}))},
        optional={"orchestration": st.one_of(NODES, VALUES)},
    ).map(json.dumps),
)


def _frame_case(raw):
    try:
        event = parse_event(raw)
    except DeviceError as err:
        assert "\n" not in str(err)
        return
    assert isinstance(event.name, str) and isinstance(event.orchestration, str)
    assert event.progress is None or 0 <= event.progress <= 1


@settings(max_examples=200, deadline=None)
@given(raw=FRAMES)
def test_fuzz_event_frames(raw):
    _frame_case(raw)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None)
@given(raw=FRAMES)
def test_fuzz_event_frames_long(raw):
    _frame_case(raw)


@pytest.mark.parametrize("key", [m.key for m in models()])
def test_every_mock_model_emits_its_events(quilt, key):
    model = get_model(key)
    with (
        MockBridge(model=key) as mock,
        BridgeDisplay(mock.address, events=mock.events_address) as lkg,
    ):
        lkg.show(quilt)
        assert lkg.shown.fields["playlist_name"] == lkg.playlist
        mock.plug()
        plugged = lkg.events.wait_for(lambda e: e.name == "Monitor Connect", timeout_s=10)
    cal = model.calibration
    assert (plugged.fields["width"], plugged.fields["height"]) == (cal.screen_w, cal.screen_h)
    assert plugged.fields["hw"] == model.hardware_version
    assert plugged.fields["hw_long_name"] == model.name


def test_our_subscriber_reads_an_independent_websocket_server(vendor_modules):
    """The `ws` package's server (an independent RFC 6455 implementation) plays the event
    stream: our client subscribes, answers its ping, and reads a 100 kB frame (64-bit
    length) and a fragmented one, in order, then sees the close."""
    import os
    import subprocess

    from .conftest import NODE_DIR

    proc = subprocess.Popen(
        ["node", str(NODE_DIR / "ws_server.js")],
        env={**os.environ, "H2L_NODE_MODULES": str(vendor_modules)},
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        port = json.loads(proc.stdout.readline())["port"]
        events = BridgeEvents(f"ws://127.0.0.1:{port}/event_source", "orch-x", timeout_s=10)
        assert events.wait_for(lambda e: e.name == "New Item Playing", timeout_s=20)
        got = list(events.history)
        rest = [json.loads(line) for line in proc.communicate(timeout=30)[0].splitlines()]
    finally:
        proc.kill()
    assert [e.name for e in got] == ["Playlist Instance", "Playlist Insert", "New Item Playing"]
    assert len(got[1].fields["uri"]) == 100_000
    assert got[2].fields == {"index": 0, "playlist_name": "p1", "tag": ""}
    assert {"subscribed": "orch-x"} in rest and {"pong": True} in rest
    assert not events.alive and "closed by the peer" in events.error


# ---- the mock's event source against clients that send garbage ---------------------

CLIENT_BYTES = st.one_of(
    st.binary(max_size=300),
    st.binary(max_size=200).map(
        lambda b: (
            b"GET /event_source HTTP/1.1\r\nUpgrade: websocket\r\n"
            b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n" + b
        )
    ),
)


@pytest.fixture(scope="module")
def event_source():
    from hol2lfd_qt.lgp.mock.events import EventSource

    source = EventSource().start()
    yield source
    source.stop()


def _garbage_client_case(source, data):
    import socket

    host, port = "127.0.0.1", int(source.address.split(":")[2].split("/")[0])
    with socket.create_connection((host, port), timeout=5) as sock:
        sock.sendall(data)
        sock.shutdown(socket.SHUT_WR)
        sock.settimeout(5)
        while sock.recv(65536):  # the mock answers or closes; it never hangs or crashes
            pass


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=CLIENT_BYTES)
def test_fuzz_the_mock_event_source_with_garbage_clients(event_source, data):
    _garbage_client_case(event_source, data)


def test_the_mock_event_source_still_serves_after_garbage(event_source):
    _garbage_client_case(event_source, b"\x88\x80garbage")
    events = BridgeEvents(event_source.address, "o", timeout_s=5)
    try:
        event_source.emit("Playlist Instance", "o", name="p")
        assert events.wait_for(lambda e: e.fields.get("name") == "p", timeout_s=10)
    finally:
        events.close()
