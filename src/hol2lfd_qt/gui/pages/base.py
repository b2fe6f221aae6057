"""What every page shares: the session model, the worker pool, the settings, the banner.

A page is built from the Qt-free :class:`~hol2lfd_qt.gui.models.SessionModel` (whose events
it subscribes to), the :class:`~hol2lfd_qt.gui.workers.WorkerPool` that runs its work and
the :class:`~hol2lfd_qt.gui.settings.Settings`; it never sees the main window or another
page. Its job states go through the model's one status (:meth:`Page.begin`,
:meth:`Page.progress`, :meth:`Page.finish`, :meth:`Page.stopped`, :meth:`Page.fail`), which
the status bar, the page's banner and the Log all show.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, QUrl
from PySide6.QtGui import QDesktopServices
from PySide6.QtWidgets import QApplication, QFrame, QLabel, QScrollArea, QVBoxLayout, QWidget

from hol2lfd_qt.errors import Cancelled
from hol2lfd_qt.gui.models import SessionModel, Status
from hol2lfd_qt.gui.settings import Settings
from hol2lfd_qt.gui.widgets import ScrollContentLayout, StatusBanner
from hol2lfd_qt.gui.workers import GeneratorJob, Job, WorkerPool


class Page(QWidget):
    """A page of the main window; ``key`` names it in the window's page order."""

    key = "page"
    title = "Page"

    def __init__(
        self,
        model: SessionModel,
        pool: WorkerPool,
        settings: Settings,
        parent: QWidget | None = None,
    ):
        super().__init__(parent)
        self.model = model
        self.pool = pool
        self.settings = settings

    # -- the one status model -------------------------------------------------------------
    def log(self, message: str, level: str = "info") -> None:
        self.model.log(message, level)

    def report_error(self, where: str, err: Exception) -> None:
        """Status ``error`` (this page's banner, the status bar) and the Log, with its time."""
        self.model.report_error(where, err, page=self.key)

    fail = report_error

    def begin(self, job: str, message: str, *, steps: bool = True) -> None:
        self.model.begin(job, message, page=self.key, steps=steps)

    def progress(self, job: str, fraction: float | None, message: str) -> None:
        self.model.progress(job, fraction, message, page=self.key)

    def finish(self, job: str, message: str, *, log: bool = True) -> None:
        if log:
            self.model.finish(job, message, page=self.key)
        else:
            self.model.set_status(Status("done", message, job, self.key, 1.0))

    def stopped(self, job: str, message: str) -> None:
        self.model.stopped(job, message, page=self.key)

    def status_banner(self) -> StatusBanner:
        """A label showing the session status while it belongs to this page."""
        return StatusBanner(self.model, self.key)

    # -- layout -------------------------------------------------------------------------
    def scroll_layout(self, *, banner: bool = True) -> QVBoxLayout:
        """The page's content layout inside a scroll area (every page fits 800 × 600),
        with the status banner (``self.status``) below it, always in view."""
        outer = QVBoxLayout(self)
        outer.setContentsMargins(6, 6, 6, 6)
        inner = QWidget()
        inner.setObjectName(f"{self.key}_content")
        lay = ScrollContentLayout(inner)
        lay.setContentsMargins(0, 0, 0, 0)
        scroll = QScrollArea()
        scroll.setObjectName(f"{self.key}_scroll")
        scroll.setWidgetResizable(True)
        scroll.setFrameShape(QFrame.Shape.NoFrame)
        scroll.setWidget(inner)
        outer.addWidget(scroll, 1)
        self.scroll = scroll
        if banner:
            self.status = self.status_banner()
            outer.addWidget(self.status)
        return lay

    def page_layout(self) -> QVBoxLayout:
        """The content layout in a scroll area, without the status banner (for a page that
        places its own)."""
        return self.scroll_layout(banner=False)

    @staticmethod
    def note_banner(text: str = "") -> QLabel:
        """A yellow note (e.g. an accuracy warning), hidden while empty."""
        lab = QLabel(text)
        lab.setObjectName("note")
        lab.setWordWrap(True)
        lab.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        lab.setStyleSheet(
            "QLabel#note { background: #fff3cd; color: #664d03; "
            "border: 1px solid #e0c36c; padding: 6px; }"
        )
        lab.setVisible(bool(text))
        return lab

    # -- work -----------------------------------------------------------------------------
    def start_worker(
        self,
        worker: Job,
        *,
        progress=None,
        result=None,
        error=None,
        cancelled=None,
        done=None,
    ) -> Job:
        """Connect the job's signals to the given slots and start it on the pool.

        ``progress`` gets each yielded event, ``result`` the return value, ``error`` an
        exception (without one, the page reports it: nothing is swallowed), ``cancelled``
        a :class:`~hol2lfd_qt.errors.Cancelled`, ``done`` comes last; a warning raised in
        the thread goes to the Log."""
        what = worker.name

        def failed(err: Exception) -> None:
            if isinstance(err, Cancelled):
                if cancelled is not None:
                    cancelled()
            elif error is not None:
                error(err)
            else:
                self.report_error(what, err)

        if progress is not None and isinstance(worker, GeneratorJob):  # a function yields none
            worker.yielded.connect(progress)
        if result is not None:
            worker.returned.connect(result)
        worker.errored.connect(failed)
        worker.warned.connect(lambda w: self.log(f"{what}: {w[0]}", "warning"))
        if done is not None:
            worker.finished.connect(done)
        self.pool.start(worker)
        return worker

    def start_dir(self, kind: str) -> Path:
        """Where a file dialog for ``kind`` ("quilt", "views", "log", …) opens: the last
        folder used for it, else the session's data folder, else the home folder — never
        the working directory (a source checkout under ``make run``)."""
        last = self.settings.get(f"dirs/{kind}", "")
        for folder in (last, self.model.data_dir, Path.home()):
            if folder and Path(folder).is_dir():
                return Path(folder)
        return Path.home()

    def remember_dir(self, kind: str, path) -> None:
        """The folder of ``path`` is where the next ``kind`` dialog opens."""
        p = Path(path)
        self.settings.set(f"dirs/{kind}", str(p if p.is_dir() else p.parent))

    def save_settings(self) -> None:
        """Write this page's fields to the settings (called when the window closes)."""


def open_location(page: Page | None, url: QUrl, shown: str, what: str, model=None) -> bool:
    """Open ``url`` with the desktop's launcher (file manager, browser). Where none can be
    started (no xdg-open, a bare X server), the error says so, names ``shown`` and puts it
    on the clipboard: the action never fails silently."""
    if QDesktopServices.openUrl(url):
        return True
    QApplication.clipboard().setText(shown)
    err = OSError(
        f"no desktop launcher could open {shown} (xdg-open or a desktop is needed); "
        "the address is on the clipboard"
    )
    if page is not None:
        page.report_error(f"open {what}", err)
    elif model is not None:
        model.report_error(f"open {what}", err)
    return False


def vbox(widget: QWidget | None = None, margins: int | None = None) -> QVBoxLayout:
    lay = QVBoxLayout(widget) if widget is not None else QVBoxLayout()
    if margins is not None:
        lay.setContentsMargins(margins, margins, margins, margins)
    return lay
