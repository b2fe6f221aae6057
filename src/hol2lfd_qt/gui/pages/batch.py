"""Batch page: a queue of presets or saved jobs, per-job state and progress, run all, open
the results. Runs :func:`hol2lfd_qt.batch.run_batch` in a worker thread."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QUrl, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QProgressBar,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
)

from hol2lfd_qt.app.presets import list_presets
from hol2lfd_qt.batch import run_batch
from hol2lfd_qt.gui.jobs import batch_event, batch_jobs, fitting_range, job_result_text
from hol2lfd_qt.gui.pages.base import Page, open_location
from hol2lfd_qt.gui.widgets import ComboBox, PathField
from hol2lfd_qt.gui.workers import Job, make_job
from hol2lfd_qt.progress import CancelToken

COLUMNS = ("Job", "State", "Progress", "Result")


class BatchPage(Page):
    key = "batch"
    title = "Batch"
    finished = Signal(str)  # outcome
    job_states_changed = Signal()

    def __init__(self, model, pool, settings, parent=None):
        super().__init__(model, pool, settings, parent)
        lay = self.scroll_layout()
        lay.addLayout(self._queue_row())
        lay.addLayout(self._folder_rows())
        lay.addWidget(self._table(), 1)
        lay.addLayout(self._run_row())
        self.jobs: list[dict] = []  # {"job": Recipe, "source": str, "state", "result"}
        self._adding = 0
        self._run_out_dir = Path(self.out_dir.text())
        self.worker: Job | None = None
        self.report = None
        self._connect()
        self._fill_presets()
        self._restore_queue = [
            s
            for s in settings.get("batch/queue", []) or []
            if isinstance(s, str) and Path(s).exists()
        ]
        self._update_enabled()

    # -- building -------------------------------------------------------------------------
    def _queue_row(self) -> QHBoxLayout:
        row = QHBoxLayout()
        self.preset_combo = ComboBox()
        self.preset_combo.setObjectName("batch_preset")
        self.add_button = QPushButton("Add preset")
        self.add_button.setObjectName("batch_add")
        self.add_file_button = QPushButton("Add job file…")
        self.add_file_button.setObjectName("batch_add_file")
        self.remove_button = QPushButton("Remove")
        self.remove_button.setObjectName("batch_remove")
        row.addWidget(QLabel("Preset:"))
        row.addWidget(self.preset_combo, 1)
        for b in (self.add_button, self.add_file_button, self.remove_button):
            row.addWidget(b)
        return row

    def _folder_rows(self) -> QFormLayout:
        form = QFormLayout()
        default_out = (self.model.data_dir or Path.home()) / "hol2lfd-out"
        self.out_dir = QLineEdit(str(self.settings.get("batch/out_dir", str(default_out))))
        self.out_dir.setObjectName("batch_out")
        self.out_browse = QPushButton("Browse…")
        self.out_browse.setObjectName("batch_out_browse")
        orow = QHBoxLayout()
        orow.addWidget(self.out_dir, 1)
        orow.addWidget(self.out_browse)
        form.addRow("Output folder:", orow)
        self.data_dir_field = PathField(
            "Data folder", "", settings=self.settings, settings_key="data", directory=True
        )
        self.data_dir_field.setObjectName("batch_data_dir")
        self.data_dir_field.edit.setPlaceholderText(
            "folder of the datasets' EXR files (the Input page's data folder)"
        )
        form.addRow("Data folder:", self.data_dir_field)
        return form

    def _table(self) -> QTableWidget:
        self.table = QTableWidget(0, len(COLUMNS))
        self.table.setObjectName("batch_jobs")
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setMinimumHeight(120)
        hh = self.table.horizontalHeader()
        hh.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        hh.setSectionResizeMode(1, QHeaderView.ResizeMode.ResizeToContents)
        hh.setSectionResizeMode(2, QHeaderView.ResizeMode.Fixed)
        hh.setSectionResizeMode(3, QHeaderView.ResizeMode.Stretch)
        self.table.setColumnWidth(2, 140)
        return self.table

    def _run_row(self) -> QHBoxLayout:
        brow = QHBoxLayout()
        self.run_button = QPushButton("Run all")
        self.run_button.setObjectName("batch_run")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setObjectName("batch_cancel")
        self.open_button = QPushButton("Open results")
        self.open_button.setObjectName("batch_open")
        for b in (self.run_button, self.cancel_button, self.open_button):
            brow.addWidget(b)
        self.skip_box = QCheckBox("Skip views outside the hologram")
        self.skip_box.setObjectName("batch_skip")
        self.skip_box.setToolTip(
            "Render the views that fit and skip the others (each job's sweep, this run only)"
        )
        brow.addWidget(self.skip_box)
        self.fit_button = QPushButton("Use the angles that fit")
        self.fit_button.setObjectName("batch_fit")
        self.fit_button.setToolTip(
            "Narrow the sweep of each job whose views fell outside the hologram to the "
            "largest horizontal angle that fits (this queue only; the preset is unchanged)"
        )
        self.fit_button.setVisible(False)
        brow.addWidget(self.fit_button)
        brow.addStretch(1)
        return brow

    def _unfitting(self) -> dict[str, float]:
        """Job name -> largest horizontal angle that fits, for the jobs of the last report
        whose views fell outside the hologram."""
        jobs = self.report.jobs if self.report is not None else []
        return {
            j.name: j.max_angle_deg
            for j in jobs
            if j.state == "failed" and getattr(j, "max_angle_deg", None) is not None
        }

    def use_fitting_angles(self) -> None:
        """Narrow each such job's θ range to ±(largest angle that fits), in the queue."""
        if self.worker is not None:
            return
        narrowed = []
        for name, mx in self._unfitting().items():
            row = self._row(name)
            if row < 0:
                continue
            job = self.jobs[row]["job"]
            lo, hi = fitting_range(job.sweep.h_range_deg, mx)
            self.jobs[row]["job"] = job.with_sweep(h_range_deg=(lo, hi))
            text = f"θ narrowed to {lo:g}° … {hi:g}° (fits): Run all again"
            self.set_job(row, state="queued", fraction=0.0, result=text)
            self.log(f"batch: {name}: {text}")
            narrowed.append(name)
        self.report = None
        self.fit_button.setVisible(False)
        if narrowed:
            self.finish("batch", f"{', '.join(narrowed)}: θ narrowed to fit; Run all again")

    def _connect(self) -> None:
        self.add_button.clicked.connect(self.add_selected_preset)
        self.add_file_button.clicked.connect(self.add_job_file)
        self.remove_button.clicked.connect(self.remove_selected)
        self.run_button.clicked.connect(self.run_all)
        self.fit_button.clicked.connect(self.use_fitting_angles)
        self.cancel_button.clicked.connect(self.cancel)
        self.open_button.clicked.connect(self.open_results)
        self.out_browse.clicked.connect(self._browse_out)
        self.data_dir_field.changed.connect(lambda t: self.model.set_data_dir(t or None))
        self.model.on("data_dir", self._data_dir_changed)
        self._data_dir_changed(self.model.data_dir)

    def _data_dir_changed(self, folder) -> None:
        text = str(folder) if folder else ""
        if self.data_dir_field.text() != text:
            self.data_dir_field.edit.setText(text)

    # -- queue --------------------------------------------------------------------------
    def _fill_presets(self) -> None:
        self.preset_combo.clear()
        try:
            for p in list_presets():
                self.preset_combo.addItem(p.stem, str(p))
        except (OSError, FileNotFoundError):
            pass

    def add_selected_preset(self) -> None:
        path = self.preset_combo.currentData()
        if path:
            self.add_job(path)

    def add_job_file(self) -> None:
        paths, _ = QFileDialog.getOpenFileNames(
            self, "Add presets or job files", str(self.start_dir("jobs")),
            "Presets and jobs (*.toml *.json);;All (*)",
        )  # fmt: skip
        if paths:
            self.remember_dir("jobs", paths[0])
        for p in paths:
            self.add_job(p)

    def add_job(self, source: str | Path) -> None:
        """Queue the job(s) of a preset name, preset file or job file (resolved in a worker:
        a synthetic dataset is made on first use; missing files are named)."""

        source = str(source)
        self.begin("batch", f"adding {Path(source).stem}…")
        w = make_job(batch_jobs, source, self.model.data_dir, name="batch-add")
        w.returned.connect(lambda jobs, src=source: self._add_jobs(jobs, src))
        self._adding += 1
        self.start_worker(
            w, error=lambda err: self.report_error("batch", err), done=self._adding_done
        )

    def _adding_done(self) -> None:
        self._adding -= 1
        self._update_enabled()

    def _add_jobs(self, jobs, source: str) -> None:
        names = {j["job"].name for j in self.jobs}
        if not jobs:
            self.finish("batch", f"{Path(source).name} holds no job")
        for job in jobs:
            if job.name in names:
                self.finish("batch", f"{job.name} is already queued")
                continue
            names.add(job.name)
            self.jobs.append({"job": job, "source": source, "state": "queued", "result": ""})
            r = self.table.rowCount()
            self.table.insertRow(r)
            self.table.setItem(r, 0, QTableWidgetItem(f"{job.name} ({job.n_views} views)"))
            self.table.item(r, 0).setToolTip(source)
            self.table.setItem(r, 1, QTableWidgetItem("queued"))
            bar = QProgressBar()
            bar.setRange(0, 1000)
            bar.setValue(0)
            self.table.setCellWidget(r, 2, bar)
            self.table.setItem(r, 3, QTableWidgetItem(""))
            self.finish("batch", f"queued {job.name}")
        self._update_enabled()
        self.job_states_changed.emit()

    def remove_selected(self) -> None:
        if self.worker is not None:
            return
        for r in sorted({i.row() for i in self.table.selectedIndexes()}, reverse=True):
            self.table.removeRow(r)
            del self.jobs[r]
        self._update_enabled()

    def _browse_out(self) -> None:
        d = QFileDialog.getExistingDirectory(self, "Batch output folder", self.out_dir.text())
        if d:
            self.out_dir.setText(d)

    def showEvent(self, event):  # noqa: N802
        super().showEvent(event)
        queue, self._restore_queue = self._restore_queue, []
        for src in queue:  # the saved queue, resolved when the page is first shown
            self.add_job(src)

    def _update_enabled(self) -> None:
        running = self.worker is not None
        self.run_button.setEnabled(not running and bool(self.jobs) and not self._adding)
        self.cancel_button.setEnabled(running)
        self.remove_button.setEnabled(not running)

    # -- per-job display ----------------------------------------------------------------
    def set_job(
        self,
        index: int,
        *,
        state: str | None = None,
        fraction: float | None = None,
        result: str | None = None,
    ) -> None:
        if not 0 <= index < len(self.jobs):
            return
        job = self.jobs[index]
        if state is not None:
            job["state"] = state
            self.table.item(index, 1).setText(state)
        if fraction is not None:
            self.table.cellWidget(index, 2).setValue(int(1000 * max(0.0, min(1.0, fraction))))
        if result is not None:
            job["result"] = result
            self.table.item(index, 3).setText(result)
            self.table.item(index, 3).setToolTip(result)
        self.job_states_changed.emit()

    # -- running ------------------------------------------------------------------------
    def run_all(self) -> None:
        if self.worker is not None or not self.jobs:
            return

        out_dir = Path(self.out_dir.text().strip() or "out").resolve()
        self._run_out_dir = out_dir
        self.fit_button.setVisible(False)
        for i in range(len(self.jobs)):
            self.set_job(i, state="queued", fraction=0.0, result="")
        jobs = [j["job"] for j in self.jobs]
        if self.skip_box.isChecked():
            from dataclasses import replace

            jobs = [replace(j, sweep=replace(j.sweep, skip_out_of_bounds=True)) for j in jobs]
        self.begin("batch", f"running {len(jobs)} job(s) into {out_dir}…")
        self.worker = self.start_worker(
            make_job(run_batch, jobs, out_dir=out_dir, cancel=CancelToken(), name="batch"),
            progress=self._progress,
            result=self._result,
            error=self._error,
            cancelled=self._cancelled,
            done=self._done,
        )
        self._update_enabled()

    def _row(self, name: str) -> int:
        for i, j in enumerate(self.jobs):
            if j["job"].name == name:
                return i
        return -1

    def cancel(self) -> None:
        if self.worker is not None:
            self.worker.cancel()
            self.progress("batch", None, "cancelling the batch…")

    def _progress(self, ev) -> None:
        info = batch_event(ev, self._run_out_dir)
        if info is None:
            return
        name, state, frac, result = info
        self.set_job(self._row(name), state=state, fraction=frac, result=result)
        if ev.stage == "job":
            self.log(f"batch: {ev.message}")
            self.progress("batch", None, f"{name}: {state}")

    def _result(self, report) -> None:
        self.report = report
        for rep in report.jobs:
            self.set_job(
                self._row(rep.name),
                state=rep.state,
                fraction=1.0 if rep.state in ("rendered", "skipped") else None,
                result=job_result_text(rep, report.out_dir),
            )
        self.fit_button.setVisible(bool(self._unfitting()))
        s = report.summary()
        msg = (
            f"finished in {report.wall_s:.1f} s: {s['rendered']} rendered, "
            f"{s['skipped']} up to date, {s['failed']} failed, {s['cancelled']} cancelled"
        )
        if report.ok:
            self.finish("batch", msg)
        else:
            failed = [j for j in report.jobs if j.state == "failed"]
            why = job_result_text(failed[0], report.out_dir) if failed else ""
            reason = f" ({failed[0].name}: {why})" if failed else ""
            self.report_error("batch", RuntimeError(msg + reason))

    def _error(self, err) -> None:
        self.report_error("batch", err)

    def _cancelled(self) -> None:
        for i, j in enumerate(self.jobs):
            if j["state"] in ("queued", "running"):
                self.set_job(i, state="cancelled")
        self.stopped("batch", "batch cancelled")

    def _done(self) -> None:
        outcome = self.worker.outcome if self.worker is not None else "error"
        self.worker = None
        self._update_enabled()
        self.finished.emit(outcome or "error")

    def open_results(self) -> None:
        """Open the selected job's folder (else the output folder) with the desktop's file
        manager; where none can be started, say so and put the path on the clipboard."""
        rows = {i.row() for i in self.table.selectedIndexes()}
        target = None
        for r in rows:
            res = self.jobs[r]["result"]
            if res and Path(res).exists():
                target = Path(res) if Path(res).is_dir() else Path(res).parent
        target = target or Path(self.out_dir.text())
        open_location(self, QUrl.fromLocalFile(str(target)), str(target), "results")

    def save_settings(self) -> None:
        self.settings.set("batch/out_dir", self.out_dir.text())
        self.settings.set("batch/queue", sorted({j["source"] for j in self.jobs}))
