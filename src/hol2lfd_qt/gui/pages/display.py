"""Display page: the transport, the devices found, the connected display's model and its
calibration as a table, what was last sent (thumbnail) and the native panel image it
becomes; Send and Hide. "Start mock device" runs a mock of any catalogue model in-process
(HoloPlay Service over NNG and a Bridge stand-in) and connects to it.

Network transports (service, bridge, file) run in worker threads, so a slow or missing
service never freezes the window; the driverless window transport is a Qt window and runs
in the GUI thread. See docs/looking_glass.md, "The Display page".
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QBoxLayout,
    QComboBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
)

from hol2lfd_qt.errors import DeviceError, Hol2LFDError
from hol2lfd_qt.gui import display_jobs
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.pages.display_bridge import BridgeRelay, shown_text
from hol2lfd_qt.gui.pages.display_live import LiveSwitch
from hol2lfd_qt.gui.pages.display_parts import CalibrationTable, DeviceList, ShownImages
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.lgp.mock import MockBridge, MockService
from hol2lfd_qt.lgp.models import get_model, models, stretch_warning

TRANSPORTS = [
    ("HoloPlay Service (CBOR over NNG)", "service", "ipc:///tmp/holoplay-driver.ipc"),
    ("HoloPlay Service over websocket", "service", "ws://localhost:11222/driver"),
    ("Looking Glass Bridge (HTTP)", "bridge", "http://localhost:33334"),
    ("Driverless window on the Looking Glass screen", "window", ""),
    ("File (quilt for another player)", "file", "out"),
    ("Automatic (first that answers)", "auto", ""),
]
MOCK_LABEL = "Mock device (in-process)"
MOCK_BRIDGE_LABEL = "Mock Bridge (in-process, with its event stream)"
#: below this page width the device list goes under the transport box
NARROW_PX = 1000
#: The mock's first choice: a real Portrait unit's calibration (not the model template).
MOCK_UNIT = ("Looking Glass Portrait (portrait: a real unit's calibration)", None)


class DisplayPage(Page):
    """Connect to a Looking Glass (or a mock of any model), see it, send quilts to it."""

    key = "display"
    title = "Display"
    connected = Signal(object)  # DisplayInfo
    sent = Signal(object)
    previewed = Signal()  # the native image of the last quilt sent is shown
    device_model = Signal(str)  # catalogue key: the connected display's, else the picked

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        lay = self.scroll_layout()  # self.status: the page's banner (the one status)
        self._top = top = QHBoxLayout()
        transport = self._transport_box()
        # never squashed below its rows' height (the page scrolls instead, 800 × 600)
        transport.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Minimum)
        top.addWidget(transport, 1)
        top.addWidget(self._devices_box(), 2)
        lay.addLayout(top)
        lay.addWidget(self._connected_box(), 1)
        lay.addWidget(self._images_box(), 2)

        self.display = None
        self.info = None
        self.mock = None
        self.mock_bridge = None
        self.last_sent: np.ndarray | None = None
        self.native: np.ndarray | None = None
        self._native_ticket = 0  # the newest native image asked for
        self._sending = None
        self._discovered_cal = None
        self._busy: Job | None = None
        self.bridge = BridgeRelay(self)
        self.bridge.displayChanged.connect(self._display_changed)
        self.bridge.loading.connect(
            lambda f: self.model.progress("send", f, "Bridge is loading the quilt…", page=self.key)
        )
        self._wire()
        self._restore(settings.get("display/transport"))
        self._update_enabled()

    def resizeEvent(self, event):  # noqa: N802
        """Narrow (800 × 600): the device list under the transport, every column in view."""
        super().resizeEvent(event)
        narrow = self.width() < NARROW_PX
        want = QBoxLayout.Direction.TopToBottom if narrow else QBoxLayout.Direction.LeftToRight
        if self._top.direction() != want:
            self._top.setDirection(want)
            content = self.scroll.widget()  # its cached minimum was the other direction's
            content.layout().invalidate()
            content.updateGeometry()

    # -- building -----------------------------------------------------------------------
    def _transport_box(self) -> QGroupBox:
        box = QGroupBox("Transport")
        form = QFormLayout(box)
        self.transport = QComboBox()
        self.transport.setObjectName("transport")
        for label, kind, addr in TRANSPORTS:
            self.transport.addItem(label, (kind, addr))
        form.addRow("Transport:", self.transport)
        self.address = QLineEdit()
        self.address.setObjectName("address")
        form.addRow("Address:", self.address)
        self.model_combo = QComboBox()
        self.model_combo.setObjectName("device_model")
        self.model_combo.setToolTip(
            "The model the mock device impersonates, and whose template calibration is "
            "used while no display is connected or discovered"
        )
        self.model_combo.addItem(*MOCK_UNIT)

        for m in models():
            self.model_combo.addItem(f"{m.name} ({m.key})", m.key)
        # one Portrait entry in the list (issue 26, 7): the real unit's calibration; the
        # catalogue template stays selectable by a saved setting, not listed twice
        row = self.model_combo.findData("portrait")
        if row >= 0:
            self.model_combo.view().setRowHidden(row, True)
            item = self.model_combo.model().item(row)
            item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEnabled)  # the keys skip it
        form.addRow("Model:", self.model_combo)
        row = QHBoxLayout()
        self.connect_button = QPushButton("Connect")
        self.connect_button.setObjectName("connect")
        self.mock_button = QPushButton("Start mock device")
        self.mock_button.setObjectName("start_mock")
        self.mock_button.setToolTip("Start a mock of the chosen model here and connect to it")
        self.discover_button = QPushButton("Discover")
        self.discover_button.setToolTip(
            "Look for Looking Glass devices on USB and calibration drives"
        )
        for b in (self.connect_button, self.mock_button, self.discover_button):
            row.addWidget(b)
        form.addRow(row)
        srow = QHBoxLayout()
        self.send_button = QPushButton("Send quilt")
        self.send_button.setObjectName("send")
        self.send_button.setToolTip("Show the quilt on the display (Ctrl+E)")
        self.hide_button = QPushButton("Hide")
        self.hide_button.setObjectName("hide")
        self.disconnect_button = QPushButton("Disconnect")
        for b in (self.send_button, self.hide_button, self.disconnect_button):
            srow.addWidget(b)
        form.addRow(srow)
        self.live = LiveSwitch(self)
        form.addRow("Live:", self.live)
        return box

    def _devices_box(self) -> QGroupBox:
        box = QGroupBox("Devices")
        dv = QVBoxLayout(box)
        self.devices = DeviceList()
        dv.addWidget(self.devices)
        return box

    def _connected_box(self) -> QGroupBox:
        box = QGroupBox("Connected display")
        cv = QVBoxLayout(box)
        self.model_label = QLabel("not connected")
        self.model_label.setObjectName("connected_model")
        self.model_label.setWordWrap(True)
        self.model_label.setStyleSheet("font-weight: bold;")
        cv.addWidget(self.model_label)
        self.calibration_text = CalibrationTable()
        cv.addWidget(self.calibration_text)
        return box

    def _images_box(self) -> QGroupBox:
        self.shown = ShownImages()
        self.sent_view, self.native_view = self.shown.sent_view, self.shown.native_view
        return self.shown

    def _wire(self) -> None:
        self.transport.currentIndexChanged.connect(self._transport_changed)
        self.connect_button.clicked.connect(self.connect_display)
        self.mock_button.clicked.connect(self.toggle_mock)
        self.discover_button.clicked.connect(self.discover)
        self.send_button.clicked.connect(self.send)
        self.hide_button.clicked.connect(self.hide_quilt)
        self.disconnect_button.clicked.connect(self.disconnect_display)
        self.model_combo.currentIndexChanged.connect(lambda _i: self._publish_calibration())
        self.model.on("quilt", lambda _q: self._update_enabled())

    def _restore(self, saved) -> None:
        if isinstance(saved, list) and len(saved) >= 2:
            i = self.transport.findText(str(saved[0]))
            if i >= 0:
                self.transport.setCurrentIndex(i)
            self._transport_changed()
            if saved[1] and saved[0] != MOCK_LABEL:
                self.address.setText(str(saved[1]))
            if len(saved) >= 3:
                j = self.model_combo.findData(saved[2])
                self.model_combo.setCurrentIndex(max(j, 0))
        else:
            self._transport_changed()

    # -- state --------------------------------------------------------------------------
    def _update_enabled(self) -> None:
        busy = self._busy is not None
        have = self.display is not None
        self.connect_button.setEnabled(not busy)
        self.send_button.setEnabled(not busy and have and self.model.quilt is not None)
        self.hide_button.setEnabled(not busy and have)
        self.disconnect_button.setEnabled(not busy and have)
        self.discover_button.setEnabled(not busy)

    def _transport_changed(self, *_):
        data = self.transport.currentData()
        if data:
            self.address.setText(data[1])
            self.address.setEnabled(data[0] != "window")

    def chosen_model(self):
        """The catalogue model picked in the Model box, or ``None`` for the mock unit."""

        key = self.model_combo.currentData()
        return get_model(key) if key else None

    def calibration(self):
        """The calibration the virtual lens uses: the connected display's, else a
        discovered device's, else the chosen model's template, else ``None`` (the quilt
        page then uses the Portrait's)."""
        if self.info is not None and self.info.calibration is not None:
            return self.info.calibration
        if self._discovered_cal is not None:
            return self._discovered_cal
        model = self.chosen_model()
        return model.calibration if model is not None else None

    def _publish_calibration(self) -> None:
        """The calibration and the model (the connected display's, else the picked one)
        to the session: the sweep and quilt follow the model (Recipe.device)."""
        self.model.set_calibration(self.calibration())
        key = self.info.model if self.info is not None and self.info.model else None
        key = key or self.model_combo.currentData() or ""
        self.model.set_device(key)
        self.device_model.emit(key)

    def _run(self, func, *args, on_result, what: str) -> None:
        """Run ``func`` in a worker; ``on_result`` is called once the page is idle again
        (so the buttons it enables are enabled when its signals go out)."""
        w = make_job(func, *args, name=what)
        box: list = []
        w.returned.connect(box.append)
        w.errored.connect(lambda err: self._failed(what, err))
        w.finished.connect(lambda: self._done(on_result, box))
        self._busy = w
        self._update_enabled()
        self.pool.start(w)

    def _done(self, on_result=None, box=()) -> None:
        self._busy = None
        self._update_enabled()
        if on_result is not None and box:
            on_result(box[0])

    def _failed(self, what: str, err) -> None:
        self.report_error(what, err)  # the banner, the status bar and the Log

    # -- mock ---------------------------------------------------------------------------
    def toggle_mock(self) -> None:
        """Start a mock of the chosen model (service and Bridge) and connect to it; or,
        when one runs, stop it."""
        if self.mock is not None:
            self.stop_mock()
            return

        key = self.model_combo.currentData()
        try:
            self.mock = MockService(model=key).start()
            self.mock_bridge = MockBridge(model=key).start()
        except (Hol2LFDError, OSError) as err:
            self._failed("mock device", err)
            self.stop_mock()
            return
        self.mock_button.setText("Stop mock device")
        i = self.transport.findText(MOCK_LABEL)
        if i < 0:
            self.transport.addItem(MOCK_LABEL, ("service", self.mock.address))
            i = self.transport.findText(MOCK_LABEL)
        self.transport.setItemData(i, ("service", self.mock.address))
        if self.transport.findText(MOCK_BRIDGE_LABEL) < 0:
            self.transport.insertItem(i + 1, MOCK_BRIDGE_LABEL, ("bridge", ""))
        self.transport.setItemData(
            self.transport.findText(MOCK_BRIDGE_LABEL), ("bridge", self.mock_bridge.address)
        )
        self.transport.setCurrentIndex(i)
        self.address.setText(self.mock.address)
        name = self.mock.model.name if key else "Portrait"
        self.log(
            f"mock {name} started: service {self.mock.address}, Bridge {self.mock_bridge.address}"
        )
        self.connect_display()

    def stop_mock(self) -> None:
        """Stop the mock device (disconnecting first when connected to it)."""
        if self.mock is None:
            return
        if self.display is not None and self.info is not None:
            if self.info.address in (self.mock.address, getattr(self.mock_bridge, "address", "")):
                self.disconnect_display()
        self.mock.stop()
        if self.mock_bridge is not None:
            self.mock_bridge.stop()
        self.log("mock device stopped")
        self.mock = self.mock_bridge = None
        self.mock_button.setText("Start mock device")
        for label in (MOCK_BRIDGE_LABEL, MOCK_LABEL):
            i = self.transport.findText(label)
            if i >= 0:
                self.transport.removeItem(i)

    # -- connect ------------------------------------------------------------------------
    def connect_display(self) -> None:
        """Connect with the chosen transport and address (in a worker)."""
        self.disconnect_display()
        data = self.transport.currentData()
        if not data:
            self._failed("connect", DeviceError("choose a transport"))
            return
        kind = data[0]
        address = self.address.text().strip()
        self.begin("connect", f"connecting ({kind} {address})…".replace(" )", ")"))
        if kind == "window":  # a Qt window: must be made in the GUI thread
            # calibration: a discovered device's, the mock's, else the chosen model's;
            # without any, the window transport looks for the calibration drive / USB
            cal = self._discovered_cal or (self.mock.calibration if self.mock else None)
            cal = cal or self.calibration()
            try:
                self._connected(display_jobs.open_transport(kind, None, cal))
            except Exception as err:  # shown on the page and in the Log, not swallowed
                self._failed("connect", err)
            return
        mb = self.mock_bridge
        events = mb.events_address if mb is not None and address == mb.address else None
        self._run(display_jobs.open_transport, kind, address, None, events,
                  on_result=self._connected, what="connect")  # fmt: skip

    def _connected(self, out) -> None:
        self.display, self.info = out
        info = self.info
        if (info.model or "", info.address) != getattr(self, "_shown_for", None):
            self.shown.clear()  # what another display showed is not on this one
            self.last_sent = self.native = None
        self._shown_for = (info.model or "", info.address)
        if self.bridge.attach(self.display):
            self.log("Bridge event stream: listening (displays plugged in or out, casts shown)")
        self._publish_calibration()
        self.devices.show_devices(info)
        self.model_label.setText(info.summary())
        if info.calibration is not None:
            self.calibration_text.show_calibration(info.calibration)
        else:
            self.calibration_text.show_note("this transport reports no calibration")
        name = info.name or info.transport
        self.finish(
            "connect",
            f"connected: {name} ({info.state}) via {info.transport} {info.address or ''}, "
            f"hwid {info.hwid or '?'}, model {info.model or '?'}",
        )
        self.connected.emit(info)
        self._update_enabled()

    def disconnect_display(self) -> None:
        """Close the connection (a dead one is logged, not raised)."""
        if self.display is None:
            return
        self.live.stop()  # the session shows on this display
        self.bridge.detach()
        try:
            self.display.close()
        except Exception as err:  # closing a dead connection: report, carry on
            self.log(f"display close: {err}", "warning")
        self.display = None
        self.info = None
        self._publish_calibration()
        self.devices.show_devices(None)
        self.calibration_text.clear()
        self.model_label.setText("not connected")
        self.finish("disconnect", "disconnected")
        self._update_enabled()

    def discover(self) -> None:
        """Look for devices on USB and calibration drives (in a worker)."""
        self.begin("discover", "looking for Looking Glass devices…")
        self._run(display_jobs.discover, on_result=self._discovered, what="discover")

    def _discovered(self, devices) -> None:
        self.devices.show_devices(self.info if self.display is not None else None, devices)
        cals = [d for d in devices or [] if d.calibration is not None]
        self._discovered_cal = cals[0].calibration if cals else None
        self._publish_calibration()
        if cals and self.display is None:
            self.calibration_text.show_calibration(
                cals[0].calibration, f"from {cals[0].kind} {cals[0].name}"
            )
        n = len(devices or [])
        notes = list(getattr(devices, "notes", []) or [])
        msg = f"{n} Looking Glass device(s) found"
        if notes:
            msg += " (" + "; ".join(notes) + ")"
        if n:
            self.model.finish("discover", msg, page=self.key)
        else:  # nothing found is a warning (amber), as the Log says
            self.model.warn("discover", msg, page=self.key)

    def _display_changed(self, connected: bool, name: str) -> None:
        """Bridge says a display was plugged in or out: ask it again, list what it says."""
        if self.display is None:
            return
        what = "plugged in" if connected else "unplugged"
        self.log(f"Bridge: display {name + ' ' if name else ''}{what}")
        if not connected:  # Bridge now answers "no Looking Glass connected"
            from dataclasses import replace

            self.info = replace(self.info, state="unplugged")
            self.devices.show_devices(self.info)
            self.model_label.setText(f"Bridge reports the display {name or ''} unplugged")
            self.model.warn("display info", f"Bridge: display {name} unplugged", page=self.key)
            return
        self._run(display_jobs.call, self.display.info, on_result=self._info_again,
                  what="display info")  # fmt: skip

    def _info_again(self, info) -> None:
        self.info = info
        self.devices.show_devices(info)
        self.model_label.setText(info.summary())
        self.finish("display info", f"display {info.state}: {info.name or info.transport}")

    # -- send / hide --------------------------------------------------------------------
    def send(self) -> None:
        """Send the session's current quilt (its file when saved, else the array)."""
        if self.display is None:
            self._failed("send", DeviceError("connect to a display first"))
            return
        if self.model.quilt is None:
            self._failed("send", DeviceError("no quilt to send: run a sweep first"))
            return
        path = self.model.quilt_path
        quilt = str(path) if path is not None and path.exists() else self.model.quilt
        layout = self.model.layout
        self.begin("send", f"sending the quilt ({layout.cols} × {layout.rows})…")
        mismatch = self.aspect_mismatch(layout)
        if mismatch:
            self.log(mismatch, "warning")
        self._sending = (self.model.quilt, layout)
        if self.info.transport == "window":
            try:
                self._sent(self.display.show(quilt, layout))
            except Exception as err:  # shown on the page and in the Log, not swallowed
                self._failed("send", err)
            return
        self._run(display_jobs.show, self.display, quilt, layout, self.bridge.progress,
                  on_result=self._sent, what="send")  # fmt: skip

    def aspect_mismatch(self, layout) -> str | None:
        """:func:`hol2lfd_qt.lgp.models.stretch_warning` for the connected display."""

        warning = stretch_warning(layout, self.info.calibration if self.info else None)
        return warning and warning + " (run the sweep again: Ctrl+R)"

    def _sent(self, reply) -> None:
        where = self.info.address or self.info.name
        quilt, layout = self._sending
        self.log(f"send: reply {reply!r}"[:300])
        text = f"quilt ({layout.cols} × {layout.rows}) sent to {self.info.transport} {where}"
        if shown := shown_text(self.display):
            text += f" — {shown}"
        if self.aspect_mismatch(layout):  # a warning, with the advice (not only in the Log)
            self.model.warn("send", text + " — stretched: made for another aspect; run the "
                            "sweep again for this display (Ctrl+R)", page=self.key)  # fmt: skip
        else:
            self.finish("send", text)
        self.last_sent = quilt
        self.shown.show_sent(quilt)
        self.sent.emit(reply)
        self.preview_native(quilt, layout)

    def preview_native(self, quilt, layout) -> None:
        """The native panel image of ``quilt`` (in a worker; with the calibration of the
        connected display). Only the newest one asked for is shown: a live session's
        quilts can follow each other faster than their native images are made."""
        cal = self.calibration()
        if cal is None:
            return
        self._native_ticket = ticket = self._native_ticket + 1
        worker = make_job(display_jobs.native, quilt, layout, cal, name="native image")
        self.start_worker(worker, result=lambda image: self._show_native(image, ticket),
                          error=lambda err: self._failed("native image", err))  # fmt: skip

    def _show_native(self, image, ticket: int | None = None) -> None:
        if ticket is not None and ticket != self._native_ticket:
            return  # a newer quilt's image is on its way
        self.native = image
        self.shown.show_native(image)
        self.previewed.emit()

    def hide_quilt(self) -> None:
        """Stop showing the quilt."""
        if self.display is None:
            return
        if self.info.transport == "window":
            self.display.hide()
            self.finish("hide", "the quilt is hidden")
            return
        self.begin("hide", "hiding the quilt…")
        self._run(
            display_jobs.call,
            self.display.hide,
            on_result=lambda _r: self.finish("hide", "the quilt is hidden"),
            what="hide",
        )

    def save_settings(self) -> None:
        """Remember the transport, address and model."""
        self.settings.set(
            "display/transport",
            [self.transport.currentText(), self.address.text(), self.model_combo.currentData()],
        )

    def shutdown(self) -> None:
        """Disconnect and stop the mock (the window closes), once a live session turned
        off just before has closed (its temporary files removed)."""
        self.disconnect_display()
        self.live.wait_closed()
        self.stop_mock()
