"""CLI command ``live``: a quilt on a display that follows parameter changes from stdin.

``hol2lfd live --preset demo --transport service`` (the input and sweep flags of
``sweep``, the display flags of ``send``) renders the recipe and shows it, then reads one
change per line from stdin (``distance_m=0.0012``, ``h_range_deg=-15,15``,
``aperture_deg=4``, ``view=orthographic``, ``colour=G``, ``fit=crop``; ``quit`` or the
end of input ends it). Each change is printed when its coarse and its full quilt are
shown (``change 2 (aperture_deg=4): coarse quilt shown in 0.31 s (…)``), or when a newer
change cancelled it; a bad line is one line on stderr naming the field, and the session
goes on. Nothing is written to the user's folders (the Bridge's quilt files are
temporary). See :mod:`hol2lfd_qt.app.live`.
"""

from __future__ import annotations

import argparse
import sys
import threading

from hol2lfd_qt.app.fields import SWEEP_FIELDS, add_flag
from hol2lfd_qt.app.live import COARSE_VIEWS, LiveSession
from hol2lfd_qt.commands.inputs import add_aperture_flag, add_input_flags
from hol2lfd_qt.commands.lgp import seconds
from hol2lfd_qt.commands.optics import sweep_recipe
from hol2lfd_qt.errors import DeviceError, Hol2LFDError, ParameterError
from hol2lfd_qt.lgp import open_display

_QUIT = ("quit", "exit", "q")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "live",
        help="show a quilt on a Looking Glass that follows parameter changes read from stdin "
        "(name=value per line, quit to end)",
    )
    add_input_flags(p)
    for f in SWEEP_FIELDS:
        if f.flag and f.name != "aperture_deg":
            add_flag(p, f.name)
    add_aperture_flag(p, pixel=False, default_text="the preset's, else 6")
    p.add_argument(
        "--device",
        metavar="MODEL",
        help="a Looking Glass model (see 'hol2lfd devices --models'): its default quilt, "
        "view count and view cone unless --cols/--rows/--h-range",
    )
    p.add_argument(
        "--transport",
        default="auto",
        choices=["auto", "service", "bridge"],
        help="how to reach the display (as 'send'; default auto: the service, else the Bridge)",
    )
    p.add_argument("--address", help="service NNG address, Bridge URL or Qt screen name (window)")
    p.add_argument(
        "--timeout", type=seconds, default=5.0, help="connect and reply timeout in seconds"
    )
    p.add_argument(
        "--coarse-views",
        type=int,
        default=None,
        metavar="N",
        help="distinct views of the coarse quilt shown first, each repeated over its "
        "neighbouring tiles (default 6; 0: full quilts only)",
    )
    p.set_defaults(func=cmd_live)


class _Printer:
    """Prints each change's events as one line each (stdout; errors on stderr)."""

    def __init__(self):
        self.lock = threading.Lock()

    def __call__(self, ev) -> None:
        label = f"change {ev.change} ({ev.label[:60]})"
        with self.lock:
            if ev.kind in ("coarse", "full"):
                print(
                    f"{label}: {ev.kind} quilt shown in {ev.seconds:.2f} s ({ev.message})",
                    flush=True,
                )
            elif ev.kind == "cancelled":
                print(f"{label}: cancelled ({ev.message or 'a newer change came'})", flush=True)
            else:
                print(f"live: {label}: {ev.message}", file=sys.stderr, flush=True)


def _open(args):
    """The display: the transport asked for; ``auto``: the service, else the Bridge (the
    window needs the Qt GUI thread: the Display page's Live switch drives it)."""

    if args.transport != "auto":
        return open_display(args.transport, args.address, timeout_s=args.timeout)
    reasons = []
    for name in ("service", "bridge"):
        try:
            return open_display(name, args.address, timeout_s=args.timeout)
        except DeviceError as err:
            reasons.append(f"{name}: {err}")
    raise DeviceError("no Looking Glass answered (" + "; ".join(reasons) + ")", transport="auto")


def cmd_live(args) -> int:
    if args.coarse_views is not None and not 0 <= args.coarse_views <= 256:
        raise ParameterError(
            f"expected 0 <= N <= 256, got {args.coarse_views}", field="--coarse-views"
        )
    recipe = sweep_recipe(args)
    coarse = COARSE_VIEWS if args.coarse_views is None else args.coarse_views
    printer = _Printer()
    display = _open(args)
    try:
        session = LiveSession(
            recipe, display, data_dir=args.data_dir, coarse_views=coarse, on_event=printer
        )
        try:
            _loop(session, display)
        finally:
            session.close()
    finally:
        display.close()
    return 0


def _loop(session, display) -> None:
    """Render the recipe, then read changes until ``quit`` or the end of input; wait for
    the last change's full quilt."""
    last = session.submit(label="start")
    print(
        f"live: showing on {display.transport}; one change per line (name=value), quit to end",
        file=sys.stderr,
        flush=True,
    )
    for raw in sys.stdin:
        line = raw.strip()
        if line.lower() in _QUIT:
            break
        try:
            change = session.change(line)
        except Hol2LFDError as err:
            print(f"live: {err}", file=sys.stderr, flush=True)
            continue
        last = change if change is not None else last
    session.wait(last)
