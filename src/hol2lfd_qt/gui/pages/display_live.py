"""The Display page's "Live" switch (issue 24, item 2): while it is on, every change of
the sweep (z, θ/φ ranges, ψ, view model, colour, the display model, the fit chosen beside
the switch) re-renders the quilt
in the background (:class:`hol2lfd_qt.app.live.LiveSession`) and shows it on the connected
display — a coarse quilt first (the page says so), then the full one; a newer change
cancels the one in flight. The session writes nothing to the user's folders (the Bridge
gets temporary files, removed after).

The session's events come through a superqt ``thread_worker`` over
:meth:`LiveSession.events`, so :attr:`LiveSwitch.arrived` is emitted in the GUI thread,
in order. Turning the switch off closes the session in a helper thread: the render in
flight stops at its next FFT step, but a quilt already on its way to the display (a Bridge
that takes its time answers within its 5 s timeout) is not waited for in the GUI thread.
A new session, a disconnect and the window's close wait for that close first.
"""

from __future__ import annotations

import threading

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QCheckBox, QComboBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget
from superqt.utils import thread_worker

from hol2lfd_qt.app.live import LiveSession
from hol2lfd_qt.errors import Hol2LFDError


class LiveSwitch(QWidget):
    """The check box, its status line, and the live session it runs.

    ``page`` is the Display page: its ``display`` (connected or None), ``model`` (the
    session: its recipe and hologram), ``shown`` (the page's picture of what was sent) and
    ``log``.
    """

    arrived = Signal(object)  # a LiveEvent, in the GUI thread, in order
    stopped = Signal()
    #: (session, change, views done, views in the full quilt), emitted from the session's
    #: thread (queued to the GUI thread) while the full quilt computes
    progressed = Signal(int, int, int, int)

    def __init__(self, page, parent=None):
        super().__init__(parent)
        self.page = page
        self.session = None
        self.worker = None
        self._closing: threading.Event | None = None  # set when a background close is done
        self._close_worker = None
        self.events: list = []  # what this switch received (the page's history of it)
        self._note = ""  # what the status line says of the last quilt shown
        self._sessions = 0  # sessions opened: a closed one's late counts are not shown
        self._latest = 0  # the newest change submitted
        self._ended = 0  # the newest change whose full quilt, cancel or error arrived
        rows = QVBoxLayout(self)  # the switch and the fit, then the status line below
        rows.setContentsMargins(0, 0, 0, 0)
        row = QHBoxLayout()
        self.check = QCheckBox("re-render at every change")
        self.check.setObjectName("live")
        self.check.setToolTip(
            "Re-render the quilt and show it on the display at every change of the sweep "
            "(a coarse quilt first, then the full one)"
        )
        self.label = QLabel("off")
        self.label.setObjectName("live_status")
        self.label.setWordWrap(True)
        self.fit = QComboBox()
        self.fit.setObjectName("live_fit")
        self.fit.setToolTip("How each view fills its tile in the live quilt")
        for name in ("letterbox", "crop"):
            self.fit.addItem(name, name)
        row.addWidget(self.check)
        row.addWidget(self.fit)
        row.addStretch(1)
        rows.addLayout(row)
        rows.addWidget(self.label)
        self.check.toggled.connect(self._toggled)
        self.progressed.connect(self._progress)
        self.fit.currentIndexChanged.connect(self._changed)
        st = page.model.state.events
        for name in ("sweep", "colour", "device"):
            getattr(st, name).connect(self._changed)
        page.model.on("hologram", self._new_hologram)

    @property
    def on(self) -> bool:
        return self.session is not None

    # -- switching --------------------------------------------------------------------
    def _toggled(self, checked: bool) -> None:
        if checked:
            self.start()
        else:
            self.stop(wait=False)

    def start(self) -> None:
        """Open a live session on the connected display with the session's recipe."""

        page = self.page
        why = None
        if page.display is None:
            why = "connect to a display first"
        elif page.model.hologram is None:
            why = "load a hologram first (Input page)"
        recipe = None
        if why is None:
            try:
                recipe = self.recipe()
            except Hol2LFDError as err:
                why = str(err)
        if why is not None:
            self.label.setText(f"off: {why}")
            self.check.blockSignals(True)
            self.check.setChecked(False)
            self.check.blockSignals(False)
            return
        self.wait_closed()  # the previous session's last show comes before this one's
        self._note = "rendering…"
        self._sessions += 1
        n = self._sessions
        self.session = LiveSession(
            recipe,
            page.display,
            hologram=page.model.hologram,
            on_progress=lambda change, done, total: self.progressed.emit(n, change, done, total),
        )
        self.worker = thread_worker(self.session.events, start_thread=False)()
        self.worker.yielded.connect(self._event)
        self.worker.start()
        self.label.setText("on: rendering…")
        page.log("live mode on")
        self._latest, self._ended = self.session.submit(label="start"), 0

    def stop(self, *, wait: bool = True) -> None:
        """Close the session (cancels the render in flight; the worker then ends).

        Parameters
        ----------
        wait : bool
            Return once it is closed (a disconnect: the display is closed next). False:
            close it in a helper thread (the switch turned off) and say "off" when done.
        """
        session, self.session = self.session, None
        if session is not None:
            self.page.log("live mode off")
            if wait:
                session.close()
                self.label.setText("off")
            else:
                self.label.setText("off (finishing the quilt on its way to the display…)")
                self._close_in_background(session)
            self.stopped.emit()
        if wait:
            self.wait_closed()
        if self.check.isChecked():
            self.check.blockSignals(True)
            self.check.setChecked(False)
            self.check.blockSignals(False)

    def _close_in_background(self, session) -> None:
        done = threading.Event()

        def close() -> None:
            try:
                session.close()
            finally:
                done.set()

        self._closing = done
        self._close_worker = thread_worker(close, start_thread=False)()
        self._close_worker.finished.connect(self._closed)  # in the GUI thread
        self._close_worker.start()

    def _closed(self) -> None:
        if self._closing is not None and self._closing.is_set():
            self._closing = None
            if self.session is None:
                self.label.setText("off")

    def wait_closed(self) -> None:
        """Wait for a session closing in the helper thread (if any)."""
        closing = self._closing
        if closing is not None:
            closing.wait()
            self._closed()

    def recipe(self):
        """The session's recipe with the fit chosen here (ParameterError before a load)."""
        from dataclasses import replace

        r = self.page.model.recipe()
        return replace(r, quilt=replace(r.quilt, fit=self.fit.currentData()))

    # -- changes ----------------------------------------------------------------------
    def _changed(self, *_args) -> None:
        if self.session is None:
            return
        try:
            recipe = self.recipe()
        except Hol2LFDError as err:
            self.label.setText(f"on, waiting: {err}")
            return
        self._latest = self.session.submit(recipe, label="changed")  # newest wins; no wait

    def _new_hologram(self, _holo) -> None:
        """Another hologram: a new session for it (or off when none)."""
        if self.session is not None:
            self.stop()
            self.check.setChecked(True)

    def _event(self, ev) -> None:
        self.events.append(ev)
        if ev.kind != "coarse":
            self._ended = max(self._ended, ev.change)
        if ev.kind in ("coarse", "full"):
            note = ev.quilt.note if ev.quilt is not None else ev.kind
            self._note = f"{note} — shown in {ev.seconds:.2f} s"
            self.label.setText(f"on: {self._note}")
            if ev.quilt is not None:
                self.page.shown.show_sent(ev.quilt.quilt)
                if ev.kind == "full":  # what the panel shows of it, as after a Send
                    self.page.preview_native(ev.quilt.quilt, ev.quilt.layout)
        elif ev.kind == "error":
            self.label.setText(f"on: {ev.message}")
            self.page.log(f"live: {ev.message}", "warning")
        self.arrived.emit(ev)

    def _progress(self, session: int, change: int, done: int, total: int) -> None:
        """The full quilt's views so far, after what the line says of the last quilt."""
        stale = session != self._sessions or change != self._latest or change <= self._ended
        if self.session is None or stale:
            return  # a superseded change's, or one whose full quilt is shown already
        self.label.setText(f"on: {self._note}; full quilt: {done} of {total} views…")
