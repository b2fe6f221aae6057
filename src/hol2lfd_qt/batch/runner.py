"""``run_batch``: plan (skip what is current), run (local pool or Dask), record, report.

>>> from hol2lfd_qt.batch import jobs_from_args, run_batch        # doctest: +SKIP
>>> from hol2lfd_qt.progress import drive
>>> report = drive(run_batch(jobs_from_args(["demo"]), out_dir="out"), print)
>>> report.summary()["rendered"]
1

Progress events (:class:`~hol2lfd_qt.progress.Progress`):

* stage ``"plan"``: inputs being checked (done/total = jobs planned);
* stage ``"job"``: a job changed state; ``payload`` is its
  :class:`~hol2lfd_qt.batch.report.JobReport` (``state`` pending → running → rendered,
  or skipped / failed / cancelled, with ``views_done``/``views_total``); done/total count
  finished jobs of the batch;
* stage ``"view"``: one more view finished somewhere; done/total count views over the jobs
  being rendered; ``payload`` is that job's JobReport.

The generator returns the :class:`~hol2lfd_qt.batch.report.BatchReport`.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path

from hol2lfd_qt.app.outputs import OutputExistsError, clean_stale, prepare, restore_stale_old
from hol2lfd_qt.batch.dask_runner import run_dask
from hol2lfd_qt.batch.jobs import check_unique
from hol2lfd_qt.batch.local import cpu_count, default_workers, run_local
from hol2lfd_qt.batch.manifest import Manifest, OutputFile
from hol2lfd_qt.batch.report import BatchReport, JobReport
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.progress import Progress


def _inputs_of(job, manifest: Manifest) -> tuple[dict | None, str]:
    """Input checksums of ``job`` (or None with the reason when a file is missing)."""
    out = {}
    for part, p in _named_inputs(job).items():
        if not Path(p).is_file():
            return None, f"input file not found: {p}"
        out[part] = manifest.input_sha256(p)
    return out, ""


def _named_inputs(job) -> dict:
    """{"real": ..., "imag": ...} of an EXR-pair job, {"file": ...} of a single-file one."""
    files = job.hologram_files()
    return dict(zip(("real", "imag") if len(files) == 2 else ("file",), files, strict=True))


class _Run:
    """The state of one batch run: reports, manifest, counters (see :func:`run_batch`)."""

    def __init__(self, jobs, out_dir: Path, cancel, overwrite: bool = False):
        self.jobs = jobs
        self.out_dir = out_dir
        self.cancel = cancel
        self.overwrite = overwrite
        self.owned: dict[str, tuple[str, ...]] = {}
        self.manifest = Manifest.load(out_dir)
        self.reports = {
            j.name: JobReport(
                j.name,
                source=j.source,
                key=j.key(),
                parameters=j.parameters(),
                views_total=j.n_views,
            )
            for j in jobs
        }
        self.finished = 0
        self.inputs: dict[str, dict] = {}
        self.to_run: list = []

    def job_event(self, rep: JobReport, msg: str = "") -> Progress:
        # a snapshot: the GUI may read it in another thread while the batch goes on
        return Progress(
            "job",
            self.finished,
            len(self.jobs),
            msg or f"{rep.name}: {rep.state}",
            payload=copy.copy(rep),
        )

    def plan(self, force: bool):
        """Check every job's inputs and the manifest; fill ``to_run`` (yields events)."""

        for i, job in enumerate(self.jobs):
            yield Progress("plan", i, len(self.jobs), f"checking {job.name}")
            rep = self.reports[job.name]
            inputs, why = _inputs_of(job, self.manifest)
            if inputs is None:
                rep.state, rep.reason, rep.error_type = "failed", why, "HologramFileError"
                self.finished += 1
                yield self.job_event(rep, f"{job.name}: failed ({why})")
                continue
            files = _named_inputs(job)
            rep.inputs = {k: {"path": str(files[k]), "sha256": v} for k, v in inputs.items()}
            self.inputs[job.name] = inputs
            current, why = self.manifest.status(job, inputs)
            if current and not force:
                rep.state, rep.reason = "skipped", why
                rep.outputs = [OutputFile(**o) for o in self.manifest.jobs[job.name]["outputs"]]
                self.finished += 1
                yield self.job_event(rep)
                continue
            rep.reason = "forced" if current else why
            try:  # a job folder holding the user's files needs overwrite
                owned = prepare(
                    self.out_dir / job.name,
                    ours=self.manifest.owned(job.name),
                    overwrite=self.overwrite,
                )
            except OutputExistsError as err:
                rep.state, rep.reason, rep.error_type = "failed", str(err), "OutputExistsError"
                self.finished += 1
                yield self.job_event(rep, f"{job.name}: failed ({err})")
                continue
            self.owned[job.name] = tuple(sorted(owned))
            self.to_run.append(job)
            yield self.job_event(rep, f"{job.name}: to render ({rep.reason})")
        self.manifest.save()  # input checksums cached even if the run is interrupted

    def outcome(self, out, job) -> None:
        """Record a job's outcome in its report and in the manifest."""
        rep = self.reports[out.name]
        rep.timings, rep.worker = out.timings, out.worker or rep.worker
        rep.peak_rss_bytes = out.peak_rss_bytes
        self.finished += 1
        if out.ok:
            rep.state, rep.outputs = "rendered", list(out.outputs)
            rep.views_rendered, rep.views_done = out.views_rendered, out.views_rendered
            rep.skipped_views, rep.clip = out.skipped_views, out.clip
            self.manifest.record(job, self.inputs[out.name], out.outputs)
        else:
            rep.state = "cancelled" if out.cancelled else "failed"
            rep.reason, rep.error_type = out.error, out.error_type
            rep.max_angle_deg = getattr(out, "max_angle_deg", None)
            self.manifest.forget(out.name)  # its folder may be the old one or gone
        self.manifest.save()

    def consume(self, messages):
        """Turn runner messages into reports and events."""
        views_total = sum(j.n_views for j in self.to_run)
        views_done = 0
        by_name = {j.name: j for j in self.to_run}
        for msg in messages:
            kind, name = msg[0], (msg[1] if msg[0] != "outcome" else msg[1].name)
            rep = self.reports.get(name)
            if rep is None or rep.state in ("rendered", "failed", "cancelled"):
                continue  # a late progress message of a job that has ended
            if kind == "started":
                rep.state, rep.worker = "running", msg[2]
                yield self.job_event(rep, f"{name}: running on {msg[2]}")
            elif kind == "view":
                rep.views_done = msg[2]
                views_done += 1
                text = f"{name}: view {msg[2]}/{msg[3]}"
                yield Progress("view", views_done, views_total, text, payload=copy.copy(rep))
            elif kind == "outcome":
                self.outcome(msg[1], by_name[name])
                yield self.job_event(rep)

    def tidy(self) -> None:
        """Remove the staging folders of jobs whose worker process is gone (killed by a
        signal), and put back an old folder a killed install set aside."""
        for job in self.to_run:
            restore_stale_old(self.out_dir, job.name)
            clean_stale(self.out_dir, job.name)

    def close_reports(self) -> None:
        """Jobs the runner ended without an outcome (cancel, crash) are said so."""
        for rep in self.reports.values():
            if rep.state in ("pending", "running"):
                cancelled = self.cancel is not None and self.cancel.cancelled
                rep.state = "cancelled" if cancelled else "failed"
                rep.reason = rep.reason or "the runner ended before this job finished"


def _runner(run: _Run, *, scheduler, workers, processes, dashboard=None):
    """(label, worker count, message generator) of the chosen runner."""
    to_run, out_dir, cancel = run.to_run, run.out_dir, run.cancel
    targets = {"owned": run.owned, "overwrite": run.overwrite}
    if scheduler is None:
        n = workers or default_workers(to_run)
        return "local-pool", n, run_local(to_run, out_dir, workers=n, cancel=cancel, **targets)
    if not isinstance(scheduler, str) or not scheduler:
        raise ParameterError(
            f"expected 'local' or a scheduler address, got {scheduler!r}", field="scheduler"
        )

    n = workers or (cpu_count() if scheduler == "local" else 0)
    label = "dask-local" if scheduler == "local" else f"dask:{scheduler}"
    messages = run_dask(
        to_run,
        out_dir,
        scheduler=scheduler,
        workers=workers,
        cancel=cancel,
        processes=processes,
        dashboard=dashboard,
        **targets,
    )
    return label, n, messages


def run_batch(
    jobs,
    *,
    out_dir,
    scheduler: str | None = None,
    workers: int | None = None,
    cancel=None,
    force: bool = False,
    processes: bool = True,
    overwrite: bool = False,
    dashboard: str | None = None,
):
    """Render ``jobs`` into ``out_dir`` (a generator of Progress; returns a BatchReport).

    Parameters
    ----------
    jobs : iterable of Recipe
        Unique names (each gets ``<out_dir>/<name>/``).
    out_dir : path
        Output folder; holds ``hol2lfd-manifest.json``.
    scheduler : None, "local" or str
        None: the local spawn process pool. ``"local"``: a Dask LocalCluster. Anything else:
        the address of a Dask scheduler to join.
    workers : int, optional
        Worker processes (default: sized to the cores, the jobs and the memory; for Dask
        "local", the cores).
    cancel : CancelToken, optional
        Cancels pending jobs and interrupts running ones between FFT steps.
    force : bool
        Re-render even the jobs the manifest says are current.
    processes : bool
        Dask LocalCluster only: worker processes (True) or threads of this process.
    dashboard : str, optional
        Dask "local" only: ``host:port`` of the scheduler's dashboard; None (default): no
        dashboard. The local cluster listens on loopback only.
    overwrite : bool
        Render into job folders that hold files the program did not make (they are kept
        unless a new output has the same name); without it such a job fails, untouched.

    Returns
    -------
    BatchReport
        Every job's state; jobs that never finished are "cancelled" or "failed".
    """
    t0 = time.perf_counter()
    jobs = check_unique(list(jobs))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    run = _Run(jobs, out_dir, cancel, overwrite)
    yield from run.plan(force)
    label, n_workers, messages = _runner(
        run, scheduler=scheduler, workers=workers, processes=processes, dashboard=dashboard
    )
    t_run = time.perf_counter()
    try:
        yield from run.consume(messages)
    finally:
        close = getattr(messages, "close", None)
        if close is not None:
            close()
        run.close_reports()
        if scheduler in (None, "local"):  # this machine's workers: tidy what killed ones left
            run.tidy()
    t_end = time.perf_counter()
    return BatchReport(
        jobs=[run.reports[j.name] for j in jobs],
        out_dir=str(out_dir),
        scheduler=label,
        workers=n_workers if run.to_run else 0,
        wall_s=t_end - t0,
        render_wall_s=(t_end - t_run) if run.to_run else 0.0,
    )
