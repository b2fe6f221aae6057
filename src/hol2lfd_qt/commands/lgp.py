"""CLI commands for the Looking Glass: ``devices``, ``send``, ``mock-device``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from pathlib import Path

from hol2lfd_qt.app.quilts import quilt_layout_of
from hol2lfd_qt.errors import DeviceError, Hol2LFDError, ParameterError
from hol2lfd_qt.lgp import Calibration, discover_devices, open_display
from hol2lfd_qt.lgp.mock import MockBridge, MockService, make_fake_calibration_drive
from hol2lfd_qt.lgp.models import get_model, models, stretch_warning
from hol2lfd_qt.lgp.service import pick_service_device


def seconds(text: str) -> float:
    """``--timeout`` values: a finite number of seconds above 0 (at most a day)."""
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= 86400):
        raise argparse.ArgumentTypeError(f"expected seconds in (0, 86400], got {text!r}")
    return value


def tcp_port(text: str) -> int:
    """``--bridge-port`` values: 0 (a free port) .. 65535."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(
            f"expected a port in 0..65535 (0: a free one), got {text!r}"
        )
    return value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "devices",
        help="list Looking Glass devices (USB, calibration drives, HoloPlay Service, Bridge)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument(
        "--address",
        help="HoloPlay Service address to probe (default ipc:///tmp/holoplay-driver.ipc)",
    )
    p.add_argument("--bridge", help="Bridge URL to probe (default http://localhost:33334)")
    p.add_argument(
        "--drive-root",
        action="append",
        type=Path,
        help="folder holding mounted drives (repeatable; default the OS's)",
    )
    p.add_argument("--timeout", type=seconds, default=1.0, help="probe timeout in seconds")
    p.add_argument(
        "--models",
        action="store_true",
        help="print the catalogue of Looking Glass models (the values --device takes)",
    )
    p.set_defaults(func=cmd_devices)
    _register_send(sub)
    _register_mock(sub)


def _register_send(sub) -> None:
    p = sub.add_parser("send", help="show a quilt on the Looking Glass")
    p.add_argument("quilt", type=Path, help="quilt image (layout from metadata or _qs name)")
    p.add_argument(
        "--transport", default="auto", choices=["auto", "service", "bridge", "window", "file"]
    )
    p.add_argument(
        "--address",
        help="service NNG address, Bridge URL, output folder/file "
        "(file) or Qt screen name (window)",
    )
    p.add_argument(
        "--calibration",
        type=Path,
        help="visual.json for the window transport (default: found on the calibration drive / USB)",
    )
    p.add_argument(
        "--device",
        metavar="MODEL",
        help="the model meant (see devices --models): its template calibration for the "
        "window transport, and a check that the connected display is that model",
    )
    p.add_argument(
        "--timeout",
        type=seconds,
        default=5.0,
        help="limit of each exchange with the device, and of the wait for Bridge to "
        "report the quilt playing, in seconds",
    )
    p.add_argument(
        "--events",
        metavar="WS_URL",
        help="bridge transport: Bridge's event stream (default ws://<bridge host>:9724/"
        "event_source); the cast is confirmed when Bridge reports it playing",
    )
    p.add_argument(
        "--no-wait",
        action="store_true",
        help="window transport: return at once instead of waiting for Escape",
    )
    p.set_defaults(func=cmd_send)


def _register_mock(sub) -> None:
    p = sub.add_parser(
        "mock-device",
        help="run a mock Looking Glass (HoloPlay Service "
        "over NNG, and a Bridge stand-in) until interrupted",
    )
    p.add_argument(
        "--address",
        help="NNG address to listen on (default: a short /tmp ipc "
        "path; tcp://127.0.0.1:0 or ws://127.0.0.1:0/driver pick a free port)",
    )
    p.add_argument(
        "--model",
        "--device",
        dest="model",
        metavar="MODEL",
        help="the model to impersonate (see devices --models; default: the mock Portrait)",
    )
    p.add_argument(
        "--bridge-port", type=tcp_port, default=0, help="Bridge mock port (default: a free one)"
    )
    p.add_argument(
        "--events-port",
        type=tcp_port,
        default=0,
        help="Bridge mock's event stream port (default: a free one; Bridge's own is 9724)",
    )
    p.add_argument("--no-bridge", action="store_true", help="do not start the Bridge mock")
    p.add_argument(
        "--no-device",
        action="store_true",
        help="answer as if no Looking Glass were connected (error 4)",
    )
    p.add_argument("--drive", type=Path, help="also create a fake calibration drive here")
    p.set_defaults(func=cmd_mock_device)


def _probe(transport: str, address: str | None, timeout_s: float) -> dict:
    try:
        with open_display(transport, address, timeout_s=timeout_s) as display:
            info = display.info()
            return {
                "transport": transport,
                "address": getattr(display, "address", address),
                "ok": True,
                "name": info.name,
                "hwid": info.hwid,
                "model": info.model,
                "calibration": info.calibration.to_visual_json() if info.calibration else None,
                "message": "",
            }
    except Hol2LFDError as err:
        return {"transport": transport, "address": address, "ok": False, "message": str(err)}


def model_table() -> list[dict]:
    """The catalogue as table rows (key, name, serial prefixes, panel, DPI, quilt, cone).

    Returns
    -------
    list of dict
    """

    rows = []
    for m in models():
        cal, q = m.calibration, m.quilt
        rows.append(
            {
                "key": m.key,
                "name": m.name,
                "serial": "/".join(m.serial_prefixes),
                "panel": f"{cal.screen_w}×{cal.screen_h}",
                "dpi": f"{cal.dpi:g}",
                "quilt": f"{q.cols}×{q.rows} in {q.width}×{q.height} a{q.aspect:.4g}",
                "cone": f"{cal.view_cone_deg:g}°",
            }
        )
    return rows


def _print_models(as_json: bool) -> int:
    if as_json:
        print(json.dumps({"models": [m.to_dict() for m in models()]}, indent=2))
        return 0
    rows = model_table()
    heads = {"key": "KEY", "name": "NAME", "serial": "SERIAL", "panel": "PANEL"}
    heads |= {"dpi": "DPI", "quilt": "QUILT", "cone": "CONE"}
    widths = {k: max(len(heads[k]), *(len(r[k]) for r in rows)) for k in heads}
    for row in [heads, *rows]:
        print("  ".join(row[k].ljust(widths[k]) for k in heads).rstrip())
    return 0


def cmd_devices(args) -> int:
    if args.models:
        return _print_models(args.json)
    devices = discover_devices(drive_roots=args.drive_root)
    services = [
        _probe("service", args.address, args.timeout),
        _probe("bridge", args.bridge, args.timeout),
    ]
    if args.json:
        print(
            json.dumps(
                {
                    "devices": [d.to_dict() for d in devices],
                    "notes": devices.notes,
                    "services": services,
                },
                indent=2,
            )
        )
        return 0
    if not devices:
        print("no Looking Glass found over USB or on a calibration drive")
    for d in devices:
        where = str(d.path) if d.path else f"USB bus {d.bus} address {d.address}"
        print(f"{d.kind:6s} {d.name} {d.serial or d.hwid} [{d.state}] {where}")
        if d.message:
            print(f"       {d.message}")
    for note in devices.notes:
        print(f"note: {note}")
    for s in services:
        state = s["message"]
        if s["ok"]:
            state = f"answers: {s['name']} {s['hwid']} (model {s['model'] or 'unknown'})"
        print(f"{s['transport']:8s} {state}")
    return 0


def cmd_send(args) -> int:
    if not args.quilt.is_file():
        raise ParameterError(f"{args.quilt}: no such quilt file", field="quilt")
    layout, _ = quilt_layout_of(args.quilt)  # a clear error for unreadable quilts first
    model = get_model(args.device) if args.device else None
    calibration = Calibration.from_visual_json(args.calibration) if args.calibration else None
    if calibration is None and model is not None and args.transport == "window":
        calibration = model.calibration
    options = {"events": args.events} if args.transport == "bridge" and args.events else {}
    display = open_display(
        args.transport, args.address, timeout_s=args.timeout, calibration=calibration, **options
    )
    try:
        if model is not None and display.transport in ("service", "bridge"):
            _check_model(display, model)
        start = time.perf_counter()
        if display.transport == "bridge":
            result = display.show(args.quilt, progress=_loading_printer())
        else:
            result = display.show(args.quilt)
        elapsed = time.perf_counter() - start
        where = f" → {result}" if display.transport == "file" else ""
        print(f"sent {args.quilt} via {display.transport}{where} in {elapsed:.2f} s")
        if display.transport == "bridge":
            _say_shown(display)
        _warn_stretched(display, layout)
        if display.transport == "window" and not args.no_wait:
            print("showing full-screen; press Escape on it to return")
            display.wait_closed()
    finally:
        display.close()
    return 0


def _loading_printer():
    """Bridge's loading progress on stdout, one line per tenth."""
    said = set()

    def show(fraction: float) -> None:
        tenth = int(fraction * 10)
        if tenth not in said:
            said.add(tenth)
            print(f"Bridge loading the quilt: {fraction:.0%}", flush=True)

    return show


def _say_shown(display) -> None:
    if display.shown is not None:
        fields = display.shown.fields
        print(
            f"shown: Bridge reports playlist {fields.get('playlist_name')} entry "
            f"{fields.get('index')} playing"
        )
    else:
        print(f"note: not confirmed by Bridge ({display.events_error})", file=sys.stderr)


def _warn_stretched(display, layout) -> None:
    """On stderr: the quilt was made for another panel shape than the display's (as far
    as it is known without another request: the service's connect-time reply, the
    window's calibration)."""

    cal = getattr(display, "calibration", None) if display.transport == "window" else None
    if display.transport == "service" and getattr(display, "init_reply", None):
        with contextlib.suppress(Hol2LFDError):  # no device: nothing to compare with
            cal = pick_service_device(display.init_reply, display.target_display).calibration
    warning = stretch_warning(layout, cal)
    if warning:
        print(f"warning: {warning}", file=sys.stderr)


def _check_model(display, model) -> None:
    """Refuse to send to a connected display of another model than ``--device`` names."""

    info = display.info()
    if info.model and info.model != model.key:
        raise DeviceError(
            f"--device {model.key}: the connected display is a {info.model} "
            f"({info.hwid or info.name})",
            transport=display.transport,
        )


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def cmd_mock_device(args) -> int:
    import signal

    # stop cleanly on Ctrl-C even when started in the background (where shells ignore
    # SIGINT), and on SIGTERM
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _interrupt)
    service = MockService(args.address, model=args.model, no_device=args.no_device).start()
    bridge = None
    if not args.no_bridge:
        bridge = MockBridge(
            model=args.model,
            no_device=args.no_device,
            port=args.bridge_port,
            events_port=args.events_port,
        )
    try:
        if bridge is not None:
            bridge.start()
        print(f"mock HoloPlay Service listening at {service.address}")
        if bridge is not None:
            print(f"mock Looking Glass Bridge at {bridge.address}")
        print(f"mock model: {service.model.key} ({service.model.name}, {service.calibration.hwid})")
        if bridge is not None:
            print(f"mock Bridge event stream at {bridge.events_address}")
        if args.drive:
            print(f"fake calibration drive at {make_fake_calibration_drive(args.drive)}")
        print(f"try: hol2lfd send QUILT --transport service --address {service.address}")
        print("press Ctrl-C to stop", flush=True)
        seen = 0
        while True:
            time.sleep(0.2)
            while seen < len(service.received):
                r = service.received[seen]
                seen += 1
                extra = f", {len(r.bin)} bytes" if r.bin else ""
                print(f"  request {seen}: {r.verb or '?'} → error {r.error}{extra}", flush=True)
    except KeyboardInterrupt:
        print(f"stopped after {len(service.received)} requests", file=sys.stderr)
    finally:
        service.stop()
        if bridge is not None:
            bridge.stop()
    return 0
