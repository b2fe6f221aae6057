"""The Display page and Bridge's event stream (issue 24, item 1): the Bridge client's
listeners run on the stream's reader thread, so they only emit the signals of a
:class:`BridgeRelay` (queued into the GUI thread); the page reacts there — a display
plugged in or out (Monitor Connect / Disconnect) updates the device list, Progress events
move the bar while Bridge loads a quilt."""

from __future__ import annotations

from PySide6.QtCore import QObject, Signal


class BridgeRelay(QObject):
    """Qt signals for a BridgeDisplay's listeners (emitted from its reader thread)."""

    displayChanged = Signal(bool, str)  # noqa: N815 - Qt signal name (connected, name)
    loading = Signal(float)  # Bridge's Progress while it loads a quilt (0..1)

    def __init__(self, parent=None):
        super().__init__(parent)
        self._unsubscribe: list = []

    def attach(self, display) -> bool:
        """Listen to ``display``'s event stream (when it is a Bridge with one)."""
        self.detach()
        on_change = getattr(display, "on_display_change", None)
        if on_change is None or getattr(display, "events", None) is None:
            return False
        unsub = on_change(
            lambda connected, event: self.displayChanged.emit(
                bool(connected), str(event.fields.get("hw_long_name", "") or "")
            )
        )
        if unsub is not None:
            self._unsubscribe.append(unsub)
        return unsub is not None

    def detach(self) -> None:
        for unsub in self._unsubscribe:
            try:
                unsub()
            except Exception:  # noqa: BLE001 - a closed stream: nothing to unsubscribe
                pass
        self._unsubscribe = []

    def progress(self, fraction: float) -> None:
        """The ``progress=`` of ``BridgeDisplay.show`` (called on the reader thread)."""
        self.loading.emit(float(fraction))


def shown_text(display) -> str:
    """What the Bridge's event stream said of the last cast: "shown (New Item Playing …)",
    or why the cast is unconfirmed; "" for other transports."""
    if getattr(display, "events", None) is None or not hasattr(display, "shown"):
        return ""
    ev = display.shown
    if ev is not None:
        return f"shown: Bridge reports New Item Playing (playlist {ev.fields.get('playlist_name', '?')})"
    return f"not confirmed: {display.events_error}" if display.events_error else ""
