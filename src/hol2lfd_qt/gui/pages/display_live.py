"""The Display page's "Live" switch (issue 24, item 2): while it is on, every change of
the sweep (z, θ/φ ranges, ψ, view model, colour, the display model, the fit chosen beside
the switch) re-renders the quilt
in the background (:class:`hol2lfd_qt.app.live.LiveSession`) and shows it on the connected
display — a coarse quilt first (the page says so), then the full one; a newer change
cancels the one in flight. The session writes nothing to the user's folders (the Bridge
gets temporary files, removed after).

The session's events come through a superqt ``thread_worker`` over
:meth:`LiveSession.events`, so :attr:`LiveSwitch.arrived` is emitted in the GUI thread,
in order.
"""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QCheckBox, QComboBox, QHBoxLayout, QLabel, QWidget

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

    def __init__(self, page, parent=None):
        super().__init__(parent)
        self.page = page
        self.session = None
        self.worker = None
        self.events: list = []  # what this switch received (the page's history of it)
        row = QHBoxLayout(self)
        row.setContentsMargins(0, 0, 0, 0)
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
        row.addWidget(self.label, 1)
        self.check.toggled.connect(self._toggled)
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
            self.stop()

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
        from superqt.utils import thread_worker

        self.session = LiveSession(recipe, page.display, hologram=page.model.hologram)
        self.worker = thread_worker(self.session.events, start_thread=False)()
        self.worker.yielded.connect(self._event)
        self.worker.start()
        self.label.setText("on: rendering…")
        page.log("live mode on")
        self.session.submit(label="start")

    def stop(self) -> None:
        """Close the session (cancels the render in flight; the worker then ends)."""
        session, self.session = self.session, None
        if session is not None:
            session.close()
            self.page.log("live mode off")
            self.label.setText("off")
            self.stopped.emit()
        if self.check.isChecked():
            self.check.blockSignals(True)
            self.check.setChecked(False)
            self.check.blockSignals(False)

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
        self.session.submit(recipe, label="changed")  # the newest wins; never blocks

    def _new_hologram(self, _holo) -> None:
        """Another hologram: a new session for it (or off when none)."""
        if self.session is not None:
            self.stop()
            self.check.setChecked(True)

    def _event(self, ev) -> None:
        self.events.append(ev)
        if ev.kind in ("coarse", "full"):
            note = ev.quilt.note if ev.quilt is not None else ev.kind
            self.label.setText(f"on: {note} — shown in {ev.seconds:.2f} s")
            if ev.quilt is not None:
                self.page.shown.show_sent(ev.quilt.quilt)
        elif ev.kind == "error":
            self.label.setText(f"on: {ev.message}")
            self.page.log(f"live: {ev.message}", "warning")
        self.arrived.emit(ev)
