"""What the services answer, checked in one place (lgp/replies.py): malformed replies are
one-line DeviceErrors naming the field, never tracebacks (issue 15); both reply shapes
(``defaultQuilt``/``calibration`` as maps or JSON strings) are read. Hypothesis fuzzes the
service reply, the Bridge reply and visual.json (a few hundred examples each; 10,000 under
``-m slow``)."""

from __future__ import annotations

import json
import socket
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cbor2
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hol2lfd_qt.errors import ConfigError, DeviceError, ParameterError
from hol2lfd_qt.lgp import Calibration
from hol2lfd_qt.lgp.bridge import BridgeDisplay, unwrap
from hol2lfd_qt.lgp.mock import MockBridge, MockService
from hol2lfd_qt.lgp.models import get_model, models
from hol2lfd_qt.lgp.replies import (
    bridge_device,
    decode_reply,
    parse_bridge_reply,
    pick_service_device,
    reported_device,
)
from hol2lfd_qt.lgp.service import ServiceDisplay

GO = get_model("go")
VISUAL = GO.calibration.to_visual_json()
QUILT = {"quiltAspect": 0.5625, "quiltX": 4092, "quiltY": 4092, "tileX": 11, "tileY": 6}


def device(**over):
    base = {"hwid": "LKG-E0123", "index": 0, "state": "ok", "hardwareVersion": "go"}
    return {**base, "calibration": VISUAL, "defaultQuilt": QUILT, **over}


@pytest.mark.parametrize("as_string", [False, True])
def test_both_reply_shapes_are_read(as_string):
    shape = json.dumps if as_string else (lambda x: x)
    got = reported_device(device(calibration=shape(VISUAL), defaultQuilt=shape(QUILT)), "service")
    assert got.calibration == GO.calibration.replace(hwid="LKG-E0123")
    assert got.default_layout == GO.quilt
    assert pick_service_device({"error": 0, "devices": [got and device()]}).index == 0


@pytest.mark.parametrize("as_string", [False, True])
def test_the_bridge_client_reads_both_shapes(as_string, monkeypatch):
    with MockBridge(model="go") as mock:
        nodes = mock.device_nodes()
        if not as_string:  # maps instead of JSON strings
            inner = nodes["0"]["value"]
            inner["calibration"]["value"] = VISUAL
            inner["defaultQuilt"]["value"] = QUILT
        monkeypatch.setattr(mock, "device_nodes", lambda: nodes)
        with BridgeDisplay(mock.address) as lkg:
            info = lkg.info()
    assert info.model == "go" and info.default_layout == GO.quilt
    assert info.calibration.screen_w == 1440


@pytest.mark.parametrize(
    "entry, field",
    [
        (device(index="abc"), "index"),
        (device(index=2**70), "index"),
        (device(calibration={**VISUAL, "pitch": 2**1100}), "pitch"),
        (device(calibration={**VISUAL, "pitch": {"value": 2**1100}}), "pitch"),
        (device(calibration=json.dumps(VISUAL).replace("80.7", "1" + "0" * 400, 1)), "pitch"),
        (device(calibration="{not json"), "calibration"),
        (device(calibration="[" * 100 + "]" * 100), "calibration"),
        (device(defaultQuilt={**QUILT, "tileX": float("inf")}), "tileX"),
        (device(defaultQuilt={**QUILT, "quiltX": "wide"}), "quiltX"),
        (device(hwid=["LKG"]), "hwid"),
        (device(windowCoords={"x": "left", "y": 0}), "windowCoords"),
    ],
)
def test_a_malformed_device_names_its_field(entry, field):
    with pytest.raises(DeviceError) as info:
        pick_service_device({"error": 0, "devices": [entry]})
    assert field in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(DeviceError) as info:
        bridge_device({"0": {**entry, "hwid": "LKG-E1"}} if field != "hwid" else [entry, 5])
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "raw, words",
    [
        (b"", "empty reply"),
        (b"\xff", "undecodable"),
        (cbor2.dumps([1, 2]), "not a map"),
        (cbor2.dumps({"error": "0"}), "non-integer error"),
        (cbor2.dumps({"error": 2**80}), "non-integer error"),
        (cbor2.dumps({"error": 4}), "error 4"),
    ],
)
def test_a_malformed_service_reply_is_one_line(raw, words):
    with pytest.raises(DeviceError, match=words):
        decode_reply(raw, verb="info")


@pytest.mark.parametrize(
    "body, words",
    [
        (b"", "empty body"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary data"),
        (b"[" * 100_000 + b"]" * 100_000, "nested deeper"),
        (b'{"status": ' * 40 + b"1" + b"}" * 40, "nested deeper"),
        (b"[1, 2]", "not an object"),
        (b'{"status": NaN', "non-JSON"),
    ],
)
def test_a_malformed_bridge_body_is_one_line(body, words):
    with pytest.raises(DeviceError, match=words):
        parse_bridge_reply(body, "available_output_devices")


class _Binary(BaseHTTPRequestHandler):
    def do_GET(self):  # noqa: N802 - http.server's hook
        self._send()

    def do_PUT(self):  # noqa: N802
        self.rfile.read(int(self.headers.get("Content-Length", 0)))
        self._send()

    def _send(self):
        body = b"\x00\x01\xfe\xff" * 64
        self.send_response(200)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


def test_a_bridge_answering_binary_200_is_a_clear_error():
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Binary)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        with pytest.raises(DeviceError, match="binary data") as info:
            BridgeDisplay(f"http://127.0.0.1:{server.server_address[1]}", timeout_s=2)
        assert info.value.transport == "bridge"
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture
def silent_listener():
    """A TCP port that accepts connections and never says anything."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(8)
    accepted = []
    stop = threading.Event()

    def accept():
        sock.settimeout(0.05)
        while not stop.is_set():
            try:
                accepted.append(sock.accept()[0])
            except TimeoutError:
                continue
            except OSError:
                return

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield sock.getsockname()[1]
    stop.set()
    thread.join(5)
    for conn in accepted:
        conn.close()
    sock.close()


@pytest.mark.parametrize(
    "address, client",
    [
        ("tcp://127.0.0.1:{port}", "nng"),
        ("ws://127.0.0.1:{port}/driver", "nng"),
        ("ws://127.0.0.1:{port}/driver", "raw"),
    ],
)
def test_a_service_that_accepts_and_never_answers_honours_the_timeout(
    silent_listener, address, client
):
    with pytest.raises(DeviceError, match="0.3 s|timed out") as info:
        ServiceDisplay(address.format(port=silent_listener), timeout_s=0.3, ws_client=client)
    assert info.value.code is None and "\n" not in str(info.value)


def test_a_bridge_that_accepts_and_never_answers_honours_the_timeout(silent_listener):
    with pytest.raises(DeviceError, match="not running|timed out") as info:
        BridgeDisplay(f"http://127.0.0.1:{silent_listener}", timeout_s=0.3)
    assert info.value.transport == "bridge"


def test_the_mocks_listen_on_loopback_only():
    with MockService("tcp://127.0.0.1:0") as service, MockBridge() as bridge:
        assert service.address.startswith("tcp://127.0.0.1:")
        assert bridge.address.startswith("http://127.0.0.1:")
        assert bridge._server.server_address[0] == "127.0.0.1"
    for address in ("tcp://0.0.0.0:0", "ws://0.0.0.0:0/driver", "tcp://[::]:0"):
        with pytest.raises(ParameterError, match="loopback only"):
            MockService(address)


# ---- Hypothesis -----------------------------------------------------------------------
ATOMS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**1100), max_value=2**1100),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.binary(max_size=12),
)
VALUES = st.recursive(
    ATOMS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=16,
)
DEVICE_KEYS = [
    "hwid",
    "index",
    "state",
    "hardwareVersion",
    "calibration",
    "defaultQuilt",
    "windowCoords",
]
DEVICES = st.fixed_dictionaries(
    {},
    optional={
        k: st.one_of(VALUES, st.just(device()[k] if k in device() else 0)) for k in DEVICE_KEYS
    },
)
CAL_KEYS = list(VISUAL)
VISUALS = st.dictionaries(st.sampled_from(CAL_KEYS), VALUES, max_size=4).map(
    lambda d: {**VISUAL, **d}
)


def _service_reply_case(reply) -> None:
    try:
        raw = cbor2.dumps(reply)
    except (ValueError, TypeError, OverflowError):
        return
    try:
        d = pick_service_device(decode_reply(raw, verb="info"))
    except DeviceError as err:
        assert "\n" not in str(err)
        return
    assert d.calibration is not None


def _bridge_body_case(body: bytes) -> None:
    try:
        reply = parse_bridge_reply(body, "available_output_devices")
        bridge_device(unwrap(reply.get("payload")))
    except DeviceError as err:
        assert "\n" not in str(err)


def _visual_case(tmp_path, data) -> None:
    path = tmp_path / "visual.json"
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        try:
            path.write_text(json.dumps(data, allow_nan=True, default=repr))
        except (ValueError, TypeError):
            return
    try:
        Calibration.from_visual_json(path)
    except ConfigError as err:
        assert "\n" not in str(err)


SERVICE_REPLIES = st.fixed_dictionaries(
    {"error": st.one_of(st.just(0), VALUES)},
    optional={"devices": st.one_of(st.lists(DEVICES, max_size=3), VALUES), "version": VALUES},
)
BRIDGE_BODIES = st.one_of(
    st.binary(max_size=300),
    st.lists(DEVICES, max_size=3).map(
        lambda ds: json.dumps(
            {
                "status": {"name": "status", "type": "WSTRING", "value": "Completion"},
                "payload": {
                    "name": "payload",
                    "type": "VARIANT_MAP",
                    "value": {str(i): {**d, "hwid": "LKG-E" + str(i)} for i, d in enumerate(ds)},
                },
            },
            default=repr,
        ).encode()
    ),
)
VISUAL_FILES = st.one_of(
    VISUALS,
    st.binary(max_size=200),
    VISUALS.map(lambda v: json.dumps(v, default=repr).encode()[:-3] + b"\xff\xfe}"),
)
FIXTURE_OK = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]


@settings(max_examples=300, deadline=None)
@given(reply=SERVICE_REPLIES)
def test_fuzz_service_replies(reply):
    _service_reply_case(reply)


@settings(max_examples=300, deadline=None)
@given(body=BRIDGE_BODIES)
def test_fuzz_bridge_replies(body):
    _bridge_body_case(body)


@settings(max_examples=300, deadline=None, suppress_health_check=FIXTURE_OK)
@given(data=VISUAL_FILES)
def test_fuzz_visual_json(tmp_path, data):
    _visual_case(tmp_path, data)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(reply=SERVICE_REPLIES)
def test_fuzz_service_replies_long(reply):
    _service_reply_case(reply)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(body=BRIDGE_BODIES)
def test_fuzz_bridge_replies_long(body):
    _bridge_body_case(body)


@pytest.mark.slow
@settings(max_examples=10_000, deadline=None, suppress_health_check=FIXTURE_OK)
@given(data=VISUAL_FILES)
def test_fuzz_visual_json_long(tmp_path, data):
    _visual_case(tmp_path, data)


@pytest.mark.parametrize("key", [m.key for m in models()])
def test_the_mock_is_any_model_over_both_protocols(key):
    model = get_model(key)
    with MockService(model=key) as service, ServiceDisplay(service.address, timeout_s=5) as lkg:
        over_service = lkg.info()
    with MockBridge(model=key) as bridge, BridgeDisplay(bridge.address, timeout_s=5) as lkg:
        over_bridge = lkg.info()
    for info in (over_service, over_bridge):
        assert info.model == key and info.name == model.hardware_version
        assert info.default_layout == model.reported_quilt  # the device's, as a unit reports it
        cal = info.calibration
        assert (cal.screen_w, cal.screen_h, cal.pitch) == (
            model.calibration.screen_w,
            model.calibration.screen_h,
            model.calibration.pitch,
        )
        assert cal.subpixel_cells == model.calibration.subpixel_cells
