"""Open a Looking Glass display by transport name (docs/looking_glass.md, "Transports").

The factory sits above the transports: it imports them (the window transport, on Qt,
only when it is used; pynng loads when the service transport connects); they import only
:mod:`hol2lfd_qt.lgp.interface`.
"""

from __future__ import annotations

from hol2lfd_qt.errors import DeviceError, Hol2LFDError, ParameterError
from hol2lfd_qt.lgp.bridge import BridgeDisplay
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.file import FileDisplay
from hol2lfd_qt.lgp.interface import Display
from hol2lfd_qt.lgp.service import ServiceDisplay

TRANSPORTS = ("auto", "service", "bridge", "window", "file")


def open_display(
    transport: str = "auto",
    address: str | None = None,
    *,
    timeout_s: float = 5.0,
    calibration: Calibration | None = None,
    **options,
) -> Display:
    """Open a display by transport name.

    Parameters
    ----------
    transport : {"auto", "service", "bridge", "window", "file"}
    address : str, optional
        Service: an NNG address (default ``ipc:///tmp/holoplay-driver.ipc``; ``ws://…``
        works too). Bridge: base URL (default ``http://localhost:33334``). File: output
        folder or file. Window: a Qt screen name. Auto: passed to the service.
    timeout_s : float
        How long to wait for a reply (service, bridge).
    calibration : Calibration, optional
        Window transport: the calibration to interleave with (else discovered from the
        calibration drive / USB). File transport: reported by ``info()``.
    **options
        Passed to the transport's class (e.g. ``name`` for the file transport).

    Returns
    -------
    Display
        The open transport (a context manager; close it when done).

    Raises
    ------
    DeviceError
        When the transport is not available; for ``auto``, naming why each one failed.
    ParameterError
        An unknown transport name.
    """
    if transport not in TRANSPORTS:
        raise ParameterError(f"expected one of {TRANSPORTS}, got {transport!r}", field="transport")
    if transport == "service":
        return ServiceDisplay(address, timeout_s=timeout_s, **options)
    if transport == "bridge":
        return BridgeDisplay(address, timeout_s=timeout_s, **options)
    if transport == "window":
        from hol2lfd_qt.lgp.window import WindowDisplay

        return WindowDisplay(calibration=calibration, screen_name=address, **options)
    if transport == "file":
        return FileDisplay(address, calibration=calibration, **options)
    reasons = []
    for name in ("service", "bridge", "window"):
        try:
            return open_display(
                name,
                address if name == "service" else None,
                timeout_s=timeout_s,
                calibration=calibration,
            )
        except Hol2LFDError as err:
            reasons.append(f"{name}: {err}")
    raise DeviceError(
        "no Looking Glass transport answered (" + "; ".join(reasons) + ")", transport="auto"
    )
