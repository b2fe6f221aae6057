"""The main window: the researcher's workflow as pages, left to right.

Input → Parameters → Preview → Run → Quilt → Display → Batch → SHT → Compare → Log. The window owns the
:class:`SessionModel`, the :class:`WorkerPool` (every computation runs in a worker thread,
so the window never freezes) and the :class:`Settings`; each page is built from those three
and talks to the others only through the model's events. The window shows the model's one
status in its status bar, does the navigation between pages (a page signals what happened,
the window shows the page that follows), and holds the menus and
shortcuts.
"""

from __future__ import annotations

from PySide6.QtCore import Qt, QUrl
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMainWindow, QMessageBox, QProgressBar, QTabWidget

from hol2lfd_qt import __version__
from hol2lfd_qt.gui.models import SessionModel, Status
from hol2lfd_qt.gui.pages.base import open_location
from hol2lfd_qt.gui.pages.batch import BatchPage
from hol2lfd_qt.gui.pages.compare import ComparePage
from hol2lfd_qt.gui.pages.display import DisplayPage
from hol2lfd_qt.gui.pages.input import InputPage
from hol2lfd_qt.gui.pages.log import LogPage
from hol2lfd_qt.gui.pages.params import ParamsPage
from hol2lfd_qt.gui.pages.preview import PreviewPage
from hol2lfd_qt.gui.pages.quilt import QuiltPage
from hol2lfd_qt.gui.pages.run import RunPage
from hol2lfd_qt.gui.pages.sht import ShtPage
from hol2lfd_qt.gui.settings import Settings
from hol2lfd_qt.gui.widgets import STATE_COLOURS, ElidedLabel
from hol2lfd_qt.gui.workers import WorkerPool
from hol2lfd_qt.lgp.models import models
from hol2lfd_qt.paths import project_root

USER_GUIDE_URL = "https://github.com/hol2lfd/hol2lfd_qt/blob/main/docs/user_guide.md"
#: the pages in workflow order (Alt+1 … Alt+9, then Alt+0, follow it); the log is built first
PAGE_CLASSES = {
    "input": InputPage,
    "params": ParamsPage,
    "preview": PreviewPage,
    "run": RunPage,
    "quilt": QuiltPage,
    "display": DisplayPage,
    "batch": BatchPage,
    "sht": ShtPage,
    "compare": ComparePage,
    "log": LogPage,
}
PAGE_ORDER = tuple(PAGE_CLASSES)
DEFAULT_SIZE = (1280, 820)


def user_guide_url() -> QUrl:
    """The local docs/user_guide.md when running from a checkout, else the web copy."""

    root = project_root()
    if root is not None and (root / "docs" / "user_guide.md").exists():
        return QUrl.fromLocalFile(str(root / "docs" / "user_guide.md"))
    return QUrl(USER_GUIDE_URL)


class MainWindow(QMainWindow):
    """hol2lfd_qt's main window. ``settings`` defaults to :class:`Settings` ()."""

    def __init__(self, settings: Settings | None = None, parent=None, *, data_dir=None):
        super().__init__(parent)
        self.setWindowTitle("hol2lfd — holograms to Looking Glass quilts")
        self.settings = settings or Settings()
        self.model = SessionModel()
        if data_dir is not None:
            self.model.set_data_dir(data_dir)
        self.pool = WorkerPool(self)
        self.tabs = QTabWidget()
        self.tabs.setDocumentMode(True)
        self.setCentralWidget(self.tabs)
        self._make_status_bar()
        self._make_pages()
        self._connect_model()
        self._connect_pages()
        self._make_actions()
        self._restore_geometry()
        page = self.settings.get("window/page")
        if page in self.pages:
            self.show_page(page)
        self.pages["params"].validate()
        self.log("hol2lfd_qt started")

    # -- building -----------------------------------------------------------------------
    def _make_pages(self) -> None:
        # the log first, so every page can write to it while it is built
        self.log_page = LogPage(self.model, self.pool, self.settings)
        self.pages: dict[str, object] = {"log": self.log_page}
        for key, cls in PAGE_CLASSES.items():
            if key != "log":
                self.pages[key] = cls(self.model, self.pool, self.settings)
        for i, key in enumerate(PAGE_ORDER):
            self.tabs.addTab(self.pages[key], f"{i + 1}  {self.pages[key].title}")

    def _make_status_bar(self) -> None:
        self._status = ElidedLabel("ready")
        self._status.setObjectName("status_text")
        self._status_progress = QProgressBar()
        self._status_progress.setRange(0, 1000)
        self._status_progress.setMaximumWidth(160)
        self._status_progress.setVisible(False)
        bar = self.statusBar()
        bar.addWidget(self._status, 1)
        bar.addPermanentWidget(self._status_progress)

    def _connect_model(self) -> None:
        m = self.model
        m.on("status", self._show_status)
        m.on("validity", lambda ok, _msg: self.run_action.setEnabled(ok))
        m.on(
            "hologram",
            self._title,
        )

    def _connect_pages(self) -> None:
        """Navigation between pages is the window's: a page says what happened (a Qt
        signal), the window decides what to show."""
        self.pages["run"].view_chosen.connect(self.show_view)
        self.pages["preview"].distance_applied.connect(self.apply_distance)

    def _title(self, hologram) -> None:
        """``hol2lfd — <hologram>``: the name once (the application sets no display name,
        which Qt would append: "hol2lfd — demo — hol2lfd")."""
        self.setWindowTitle(f"hol2lfd — {hologram.name}" if hologram is not None else "hol2lfd")

    def _show_status(self, _changed: Status) -> None:
        status = self.model.shown_status()
        self._status.setStyleSheet(f"color: {STATE_COLOURS.get(status.state, 'palette(text)')};")
        self._status.set_full_text(status.text())
        running = status.state == "running" and status.fraction is not None
        self._status_progress.setVisible(running)
        if running:
            self._status_progress.setValue(int(1000 * status.fraction))

    # -- what the pages and tools use -----------------------------------------------------
    @property
    def errors(self) -> list:
        return self.model.errors

    def status_text(self) -> str:
        """What the status bar says (the full text; the label may shorten it at a word)."""
        return self._status.full_text

    def log(self, message: str, level: str = "info") -> None:
        self.model.log(message, level)

    def report_error(self, where: str, err: Exception) -> None:
        self.model.report_error(where, err)

    def page(self, key: str):
        return self.pages[key]

    def show_page(self, key: str) -> None:
        self.tabs.setCurrentWidget(self.pages[key])

    def show_view(self, theta: float, phi: float) -> None:
        """The Preview page at the view (θ, φ) (a double-clicked Run thumbnail)."""
        self.show_page("preview")
        self.pages["preview"].show_angle(theta, phi)

    def apply_distance(self, distance_m: float) -> None:
        """Put ``distance_m`` into the sweep's distance field (autofocus's Apply)."""
        self.pages["params"].apply_distance(distance_m)

    def current_page(self) -> str:
        return next(k for k, p in self.pages.items() if p is self.tabs.currentWidget())

    # -- actions ------------------------------------------------------------------------
    def _make_actions(self) -> None:
        self._file_menu()
        self._run_menu()
        go = self.menuBar().addMenu("&Go")
        self.go_actions = []
        for i, key in enumerate(PAGE_ORDER):
            shortcut = QKeySequence(f"Alt+{(i + 1) % 10}") if i < 10 else None
            self.go_actions.append(
                self._action(go, self.pages[key].title, shortcut, self._page_slot(key))
            )
        help_menu = self.menuBar().addMenu("&Help")
        self.help_action = self._action(
            help_menu, "&User guide", QKeySequence.StandardKey.HelpContents, self.open_guide
        )
        self.about_action = self._action(help_menu, "&About hol2lfd", None, self.about)

    def _file_menu(self) -> None:
        inp, quilt = self.pages["input"], self.pages["quilt"]
        file_menu = self.menuBar().addMenu("&File")
        self.open_action = self._action(
            file_menu,
            "&Open EXR pair…",
            QKeySequence.StandardKey.Open,
            lambda: (self.show_page("input"), inp.open_files()),
        )
        self.save_action = self._action(
            file_menu, "&Save quilt as…", QKeySequence.StandardKey.Save, quilt.save_as
        )
        file_menu.addSeparator()
        self.quit_action = self._action(
            file_menu, "&Quit", QKeySequence("Ctrl+Q"), self.quit
        )  # not StandardKey.Quit: it is empty on some platforms (Windows, offscreen)

    def _run_menu(self) -> None:
        run, disp = self.pages["run"], self.pages["display"]
        run_menu = self.menuBar().addMenu("&Run")
        self.run_action = self._action(
            run_menu,
            "&Run sweep",
            QKeySequence("Ctrl+R"),
            lambda: (self.show_page("run"), run.run()),
        )
        self.cancel_action = self._action(run_menu, "&Cancel", QKeySequence("Esc"), self.cancel)
        self.send_action = self._action(
            run_menu, "Send to &display", QKeySequence("Ctrl+E"), disp.send
        )
        self.preview_action = self._action(
            run_menu, "&Preview", QKeySequence("Ctrl+P"), self._page_slot("preview")
        )
        self.autofocus_action = self._action(
            run_menu,
            "&Autofocus",
            QKeySequence("Ctrl+F"),
            lambda: (self.show_page("preview"), self.pages["preview"].autofocus()),
        )

    def _page_slot(self, key: str):
        """A slot that shows page ``key``, whatever the signal passes (QAction.triggered
        sends its ``checked`` flag, which must not land in a parameter)."""

        def slot(*_args) -> None:
            self.show_page(key)

        return slot

    def _action(self, menu, text, shortcut, slot) -> QAction:
        act = QAction(text, self)
        if shortcut is not None:
            act.setShortcut(shortcut)
            act.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        act.triggered.connect(lambda *_args, s=slot: s())
        menu.addAction(act)
        self.addAction(act)
        return act

    def cancel(self) -> None:
        """Esc: stop whatever runs (sweep, batch, SHT, autofocus, comparison)."""
        for key in ("run", "batch", "sht", "preview", "compare"):
            self.pages[key].cancel()

    def open_guide(self) -> bool:
        """F1: the user guide in the desktop's viewer; where no launcher exists, the status
        bar and the Log say so and name the guide's address (also on the clipboard)."""
        url = user_guide_url()
        shown = url.toLocalFile() if url.isLocalFile() else url.toString()
        if open_location(None, url, shown, "user guide", model=self.model):
            self.model.finish("help", f"user guide opened: {shown}")
            return True
        return False

    def about(self) -> None:
        url = user_guide_url().toString()
        displays = ", ".join(m.name for m in models())
        QMessageBox.about(
            self,
            "About hol2lfd",
            f"<h3>hol2lfd_qt {__version__}</h3>"
            "<p>Renders digital holograms (JPEG Pleno / BCOM EXR pairs) into light-field "
            f"quilts for Looking Glass displays ({displays}): NRSH-exact and fast "
            "reconstruction, quilt assembly, display output; spherical holograms (SHT) and "
            "the JPEG Pleno CTC workflows.</p>"
            f"<p>User guide: <a href='{url}'>{url}</a></p>",
        )

    # -- settings -----------------------------------------------------------------------
    def _restore_geometry(self) -> None:
        geo = self.settings.geometry()
        if geo is not None and self.restoreGeometry(geo):
            return
        w, h = DEFAULT_SIZE
        screen = self.screen()
        if screen is not None:  # small laptop screens: 90 % of the available area
            avail = screen.availableGeometry()
            w, h = min(w, int(avail.width() * 0.9)), min(h, int(avail.height() * 0.9))
        self.resize(w, h)

    def unsaved_quilts(self) -> list:
        """The session's quilts never saved to a file (lost when the window closes)."""
        return [q for q in self.model.quilts if q.path is None]

    def confirm_quit(self) -> bool:
        """With unsaved quilts, ask before they are lost (as an editor asks)."""
        unsaved = self.unsaved_quilts()
        if not unsaved:
            return True
        names = ", ".join(q.name for q in unsaved[:5]) + (" …" if len(unsaved) > 5 else "")
        answer = QMessageBox.question(
            self,
            "Quit hol2lfd?",
            f"{len(unsaved)} quilt(s) of this session are not saved ({names}). Quit and lose them?",
            QMessageBox.StandardButton.Discard | QMessageBox.StandardButton.Cancel,
            QMessageBox.StandardButton.Cancel,
        )
        return answer == QMessageBox.StandardButton.Discard

    def quit(self) -> bool:
        """Ctrl+Q: close the window, after asking when quilts are unsaved."""
        if not self.confirm_quit():
            self.model.stopped("quit", "not quitting: save the quilts first (Ctrl+S)")
            return False
        self._asked = True
        return self.close()

    def keyPressEvent(self, event):  # noqa: N802
        """Ctrl+R while Run is disabled: say why instead of doing nothing."""
        if event.matches(QKeySequence.StandardKey.Refresh) or (
            event.key() == Qt.Key.Key_R and event.modifiers() == Qt.KeyboardModifier.ControlModifier
        ):
            if not self.run_action.isEnabled():
                self.model.stopped("run", f"cannot run the sweep: {self.model.valid[1]}")
                event.accept()
                return
        super().keyPressEvent(event)

    def closeEvent(self, event):  # noqa: N802
        if event.spontaneous() and not getattr(self, "_asked", False) and not self.confirm_quit():
            event.ignore()  # the window manager's close button, with unsaved quilts
            return
        self.pool.shutdown()
        for page in self.pages.values():
            page.save_settings()
        self.settings.save_geometry(self.saveGeometry())
        self.settings.set("window/page", self.current_page())
        self.settings.sync()
        self.pages["display"].shutdown()
        self.log_page.detach()
        super().closeEvent(event)
