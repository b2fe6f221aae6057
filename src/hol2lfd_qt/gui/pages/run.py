"""Run page: the session's recipe through :func:`hol2lfd_qt.app.pipeline.run_recipe` in a
worker thread, a progress bar, view thumbnails as they finish, Cancel (effective within
about one FFT step), errors in the window and the log.

Only a complete run makes a quilt: it is added to the session's quilts as its own named
item. A cancelled or failed run changes nothing that was there before (the last complete
result and every quilt stay)."""

from __future__ import annotations

import time

from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtGui import QIcon, QPixmap
from PySide6.QtWidgets import (
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QListView,
    QListWidget,
    QListWidgetItem,
    QProgressBar,
    QPushButton,
)

from hol2lfd_qt.app.outputs import OutputExistsError, check_target, staged_folder
from hol2lfd_qt.app.pipeline import quilt_metadata, run_recipe
from hol2lfd_qt.app.views import write_sweep
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.models import QuiltItem
from hol2lfd_qt.gui.pages.base import Page
from hol2lfd_qt.gui.widgets import array_to_qimage
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.progress import CancelToken

THUMB = 112


class RunPage(Page):
    key = "run"
    title = "Run"
    view_done = Signal(object)  # a ViewResult, as it arrives
    finished = Signal(str)  # "result" | "cancelled" | "error"
    quilt_ready = Signal(object)
    views_written = Signal(str)
    view_chosen = Signal(float, float)  # (θ, φ) of a double-clicked thumbnail

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        lay = self.scroll_layout()
        lay.addLayout(self._button_row())
        self._last_summary = ""  # the line of the last complete run
        self.summary = QLabel("")
        self.summary.setWordWrap(True)
        lay.addWidget(self.summary)
        lay.addWidget(self._thumb_list(), 1)
        self.worker: Job | None = None
        self.views_received = 0
        self.views_after_cancel = 0
        self._cancel_requested = False
        self._t0 = 0.0
        self._run_hologram = None
        self._connect()
        self._update_enabled()

    # -- building -------------------------------------------------------------------------
    def _button_row(self) -> QHBoxLayout:
        row = QHBoxLayout()
        self.run_button = QPushButton("Run sweep")
        self.run_button.setObjectName("run")
        self.run_button.setToolTip("Render every view (Ctrl+R)")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setObjectName("cancel")
        self.cancel_button.setToolTip("Stop the sweep (Esc)")
        self.save_views_button = QPushButton("Save views…")
        self.save_views_button.setObjectName("save_views")
        self.save_views_button.setToolTip("Write the NRSH-named PNGs and views.json")
        for b in (self.run_button, self.cancel_button, self.save_views_button):
            row.addWidget(b)
        self.progress_bar = QProgressBar()
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setValue(0)
        self.progress_bar.setFormat("%p %")
        row.addWidget(self.progress_bar, 1)
        return row

    def _thumb_list(self) -> QListWidget:
        self.thumbs = QListWidget()
        self.thumbs.setObjectName("thumbnails")
        self.thumbs.setViewMode(QListView.ViewMode.IconMode)
        self.thumbs.setIconSize(QSize(THUMB, THUMB))
        self.thumbs.setResizeMode(QListView.ResizeMode.Adjust)
        self.thumbs.setMovement(QListView.Movement.Static)
        self.thumbs.setSpacing(4)
        self.thumbs.setMinimumHeight(THUMB + 40)
        self.thumbs.setToolTip("double-click a view to open it in the preview")
        return self.thumbs

    def _connect(self) -> None:
        self.thumbs.itemDoubleClicked.connect(self._thumb_chosen)
        self.run_button.clicked.connect(self.run)
        self.cancel_button.clicked.connect(self.cancel)
        self.save_views_button.clicked.connect(self.save_views)
        self.model.on("validity", lambda _ok, _msg: self._update_enabled())
        self.model.on("result", lambda _r: self._update_enabled())
        self.model.on("result", lambda r: r is None and setattr(self, "_last_summary", ""))

    def _thumb_chosen(self, item: QListWidgetItem) -> None:
        theta, phi = item.data(Qt.ItemDataRole.UserRole + 1)
        self.view_chosen.emit(theta, phi)  # the window shows it on the Preview page

    # -- enabling -----------------------------------------------------------------------
    def _update_enabled(self) -> None:
        running = self.worker is not None
        ok, msg = self.model.valid
        self.run_button.setEnabled(not running and ok)
        self.run_button.setToolTip("Render every view (Ctrl+R)" if ok else f"cannot run: {msg}")
        self.cancel_button.setEnabled(running)
        self.save_views_button.setEnabled(not running and self.model.result is not None)

    @property
    def running(self) -> bool:
        return self.worker is not None

    # -- running ------------------------------------------------------------------------
    def run(self) -> None:
        if self.worker is not None or not self.run_button.isEnabled():
            return

        try:
            recipe = self.model.recipe()
        except Hol2LFDError as err:
            self.report_error("sweep", err)
            return
        params = recipe.sweep
        self.thumbs.clear()
        self.views_received = 0
        self.views_after_cancel = 0
        self._cancel_requested = False
        self.progress_bar.setValue(0)
        self.summary.setText("")
        self.begin(
            "sweep", f"running {params.n_views} views ({params.engine} engine, {params.view})…"
        )
        self.log(f"sweep started: {self.model.hologram!r}, {params}")
        self._t0 = time.perf_counter()
        self._run_hologram = self.model.hologram
        # keep_views: the page shows the views and "Save views…" writes them from the result
        w = make_job(
            run_recipe,
            recipe,
            hologram=self.model.hologram,
            keep_views=True,
            cancel=CancelToken(),
            name="sweep",
        )
        self.worker = self.start_worker(
            w,
            progress=self._progress,
            result=self._result,
            error=self._error,
            cancelled=self._cancelled,
            done=self._done,
        )
        self._update_enabled()

    def cancel(self) -> None:
        if self.worker is None:
            return
        self._cancel_requested = True
        self.worker.cancel()
        self.progress("sweep", None, "cancelling (stops at the next FFT step)…")
        self.log("sweep: cancel requested")

    def _progress(self, ev) -> None:
        if ev.total:
            self.progress_bar.setValue(int(1000 * ev.done / ev.total))
        if ev.stage == "load" and (ev.message or "").startswith(("engine:", "NRSH 13:")):
            # NRSH 13's steps chose the engine (or changed the hologram): say so, not the
            # engine the sweep fields named
            self.log(f"sweep: {ev.message}")
            self.progress("sweep", None, f"running ({ev.message})…")
            return
        if ev.stage != "views" or ev.payload is None:
            if ev.stage == "quilt":  # the bar and the status bar agree: the views are done
                self.progress_bar.setValue(1000)
                self.progress("sweep", 1.0, "assembling the quilt…")
            return
        v = ev.payload
        self.views_received += 1
        if self._cancel_requested:
            self.views_after_cancel += 1
        self._add_thumb(v)
        msg = ev.message or f"view {v.index}: θ = {v.h_angle_deg:.2f}°, φ = {v.v_angle_deg:.2f}°"
        self.progress(
            "sweep", ev.done / ev.total if ev.total else None, f"{ev.done} of {ev.total} views"
        )
        self.log(f"sweep: {msg}")
        self.view_done.emit(v)

    def _add_thumb(self, v) -> None:
        pm = QPixmap.fromImage(array_to_qimage(v.image)).scaled(
            THUMB,
            THUMB,
            Qt.AspectRatioMode.KeepAspectRatio,
            Qt.TransformationMode.SmoothTransformation,
        )
        item = QListWidgetItem(QIcon(pm), f"{v.index}: {v.h_angle_deg:+.1f}°")
        item.setData(Qt.ItemDataRole.UserRole, v.index)
        item.setData(Qt.ItemDataRole.UserRole + 1, (float(v.h_angle_deg), float(v.v_angle_deg)))
        self.thumbs.addItem(item)

    def _result(self, res) -> None:
        dt = time.perf_counter() - self._t0
        if self.model.hologram is not self._run_hologram:  # another hologram was loaded
            self.stopped(
                "sweep",
                "the sweep finished, but another hologram has been loaded since: result discarded",
            )
            return
        sweep = res.sweep
        self.model.set_result(sweep)
        skipped = list(sweep.skipped)
        self._last_summary = (
            f"{len(sweep.views)} views in {dt:.1f} s"
            + (f", skipped {skipped}" if skipped else "")
            + f"; clip levels {tuple(round(float(c), 4) for c in sweep.clip)}"
        )
        self.summary.setText(self._last_summary)
        recipe, lay = res.recipe, res.layout
        meta = quilt_metadata(recipe, res.hologram, sweep)  # what the CLI writes, too
        item = self.model.add_quilt(
            QuiltItem(
                name=recipe.quilt_name,
                kind="sweep",
                quilt=res.quilt,
                layout=lay,
                fit=recipe.quilt.fit,
                sweep=sweep,
                meta=meta,
                fmt=recipe.quilt.format,
                colour=recipe.colour,
            )
        )
        self.finish(
            "sweep",
            f"done: {len(sweep.views)} views in {dt:.1f} s; quilt {item.name} "
            f"{lay.width} × {lay.height} ({lay.cols} × {lay.rows}): see the Quilt page",
        )
        self.quilt_ready.emit(res.quilt)

    def _kept(self) -> str:
        item = self.model.current_quilt()
        return f"the quilt {item.name} is kept" if item is not None else "no quilt was made"

    def _error(self, err) -> None:
        self.report_error("sweep", err)
        self.log(f"sweep failed; {self._kept()}", "warning")
        self._show_last_run()

    def _cancelled(self) -> None:
        self.stopped("sweep", f"cancelled after {self.views_received} view(s); {self._kept()}")
        self._show_last_run()

    def _show_last_run(self) -> None:
        """After a cancelled or failed sweep the page shows the last complete run again
        (its views and its line): what Save views… writes (issue 26, 5)."""
        res = self.model.result
        if res is None or not self._last_summary:
            self.summary.setText("no complete run yet: nothing to save")
            return
        views = [v for v in res.views if getattr(v, "image", None) is not None]
        if views:
            self.thumbs.clear()
            for v in views:
                self._add_thumb(v)
        self.summary.setText(f"last complete run: {self._last_summary} (Save views… writes it)")

    def _done(self) -> None:
        outcome = self.worker.outcome if self.worker is not None else "error"
        self.worker = None
        self._update_enabled()
        self.finished.emit(outcome or "error")

    # -- output -------------------------------------------------------------------------
    def save_views(self) -> None:
        if self.model.result is None:
            return
        start = str(self.start_dir("views"))
        folder = QFileDialog.getExistingDirectory(self, "Folder for the views", start)
        if folder:
            self.write_views(folder)

    def write_views(self, folder, *, overwrite: bool | None = None) -> None:
        """Write the NRSH-named PNGs and views.json into ``folder`` (in a worker), staged
        as the CLI stages its runs (:mod:`hol2lfd_qt.app.outputs`): the folder changes only
        once every file is written, an earlier save's views are replaced (never mixed)
        and files this program did not make are kept. A folder holding such files is
        written only after the person agrees (``overwrite`` None: ask)."""
        from pathlib import Path

        final = Path(folder).resolve()
        if overwrite is None:
            try:
                check_target(final)
                overwrite = False
            except OutputExistsError as err:
                if not self.confirm_overwrite(err):
                    self.stopped("write views", f"views not written: {final} left as it was")
                    return
                overwrite = True
        self.settings.set("dirs/views", str(folder))
        holo, cfg = self.model.colour_inputs()
        result = self.model.result
        output = self.model.recipe().output  # a preset's npy and PNG compression

        def job(cancel=None):
            with staged_folder(final, overwrite=overwrite) as staging:
                write_sweep(
                    result, holo, cfg, staging, npy=output.npy,
                    png_compression=output.png_compression,
                )  # fmt: skip
            return final / "views.json"

        self.begin("write views", f"writing {len(result.views)} views to {folder}…")
        self.save_views_button.setEnabled(False)
        self.start_worker(
            make_job(job, name="write views"),
            result=self._views_written,
            error=lambda err: self.report_error("write views", err),
            done=self._update_enabled,
        )

    def confirm_overwrite(self, err) -> bool:
        """Ask whether to write beside files this program did not make (``err``, an
        OutputExistsError); No is the default."""
        from PySide6.QtWidgets import QMessageBox

        shown = ", ".join(err.foreign[:3]) + (" …" if len(err.foreign) > 3 else "")
        answer = QMessageBox.question(
            self,
            "Save views",
            f"{err.folder} holds {len(err.foreign)} file(s) this program did not make "
            f"({shown}).\n\nWrite the views there anyway? Those files are kept unless a "
            "view has the same name.",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.No,
        )
        return answer == QMessageBox.StandardButton.Yes

    def _views_written(self, path) -> None:
        self.finish("write views", f"views written to {path}")
        self.views_written.emit(str(path))
