"""Log page: everything the session printed (loads, sweeps, errors with tracebacks), copyable."""

from __future__ import annotations

import logging

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QFontDatabase
from PySide6.QtWidgets import (
    QApplication,
    QFileDialog,
    QHBoxLayout,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
)

from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.io.atomic import write_text


class _Relay(QObject):
    line = Signal(str)


class QtLogHandler(logging.Handler):
    """A logging handler that forwards records to the log page (thread-safe: a queued signal)."""

    def __init__(self):
        super().__init__()
        self.relay = _Relay()
        self.setFormatter(
            logging.Formatter("%(asctime)s %(levelname)-7s %(name)s: %(message)s", "%H:%M:%S")
        )

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.relay.line.emit(self.format(record))
        except RuntimeError:  # the page is gone (window closed)
            pass


class LogPage(Page):
    key = "log"
    title = "Log"

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        lay = QVBoxLayout(self)
        self.text = QPlainTextEdit()
        self.text.setObjectName("log")
        self.text.setReadOnly(True)
        self.text.setMaximumBlockCount(20000)
        self.text.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        lay.addWidget(self.text, 1)
        row = QHBoxLayout()
        self.copy_button = QPushButton("Copy all")
        self.copy_button.setObjectName("copy_log")
        self.save_button = QPushButton("Save…")
        self.save_button.setObjectName("save_log")
        self.clear_button = QPushButton("Clear")
        self.clear_button.setObjectName("clear_log")
        row.addWidget(self.copy_button)
        row.addWidget(self.save_button)
        row.addWidget(self.clear_button)
        row.addStretch(1)
        lay.addLayout(row)
        self.copy_button.clicked.connect(self.copy)
        self.save_button.clicked.connect(self.save)
        self.clear_button.clicked.connect(self.text.clear)
        self.handler = QtLogHandler()
        self.handler.relay.line.connect(self.append)
        self._logger = logging.getLogger("hol2lfd_qt")
        self._logger.addHandler(self.handler)
        if self._logger.level == logging.NOTSET or self._logger.level > logging.INFO:
            self._logger.setLevel(logging.INFO)
        # warnings (e.g. an unknown NRSH config key) reach the log when the application
        # routes them to logging (hol2lfd gui does; tests leave pytest's handling alone)
        logging.getLogger("py.warnings").addHandler(self.handler)
        model.on("log", lambda line: self.append(line.text()))

    def append(self, line: str) -> None:
        """Add a line and keep the newest in view (unless the reader scrolled up)."""
        bar = self.text.verticalScrollBar()
        at_end = bar.value() >= bar.maximum() - 2
        self.text.appendPlainText(line)
        if at_end:
            bar.setValue(bar.maximum())

    def copy(self) -> None:
        QApplication.clipboard().setText(self.text.toPlainText())

    def save(self) -> None:
        start = str(self.start_dir("log") / "hol2lfd.log")
        path, _ = QFileDialog.getSaveFileName(self, "Save log", start, "Text (*.log *.txt)")
        if path:
            self.remember_dir("log", path)
            self.save_to(path)

    def save_to(self, path) -> None:
        try:
            write_text(path, self.text.toPlainText() + "\n")
        except OSError as err:
            self.report_error("save log", err)
            return
        self.finish("save log", f"log saved to {path}")

    def detach(self) -> None:
        self._logger.removeHandler(self.handler)
        logging.getLogger("py.warnings").removeHandler(self.handler)
