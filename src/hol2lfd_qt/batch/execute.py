"""Run one job (in whatever process a runner puts it) through the recipe pipeline.

The work is :func:`hol2lfd_qt.app.pipeline.run_recipe` (load, views, quilt, write); this
module stages the outputs in a hidden folder and moves them into place when the job has
finished (:mod:`hol2lfd_qt.app.outputs`), so a failed or cancelled job never leaves partial
output, a re-rendered job never keeps stale files, and files the user put in the job's
folder are never deleted.

:func:`execute_job` never raises for a job-level problem: it returns a
:class:`JobOutcome` with ``ok=False`` and the reason, so one failing job does not stop the
others and the failure can travel back from a worker process as plain data.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from hol2lfd_qt.app.outputs import files_under, staged_folder
from hol2lfd_qt.app.pipeline import VIEWS_DIR, run_recipe
from hol2lfd_qt.batch.manifest import describe_outputs
from hol2lfd_qt.errors import Cancelled, Hol2LFDError
from hol2lfd_qt.progress import drive

__all__ = ["VIEWS_DIR", "JobOutcome", "execute_job", "worker_label"]


@dataclass
class JobOutcome:
    """What a worker sends back for one job (small, picklable).

    Parameters
    ----------
    name : str
        The job's name.
    ok : bool
        True when the job rendered and its folder is in place.
    outputs : list of OutputFile
        Files written, relative to the batch folder, with sizes and checksums.
    views_rendered : int
        Views computed.
    skipped_views : list of int
        Views skipped (out of the hologram, by the sweep's choice).
    clip : (float, float) or None
        Clip levels used for all views.
    timings : dict of str to float
        Seconds: ``load_s``, ``sweep_s``, ``write_s``, ``total_s``.
    error, error_type : str
        Why it failed (one line) and the error's class name.
    max_angle_deg : float or None
        For views that fall outside the hologram: the largest horizontal angle that fits
        (what the window offers to use instead).
    cancelled : bool
        The job was cancelled.
    worker : str
        ``host:pid`` of the process that ran it.
    peak_rss_bytes : int
        Peak resident memory of that process.
    """

    name: str
    ok: bool
    outputs: list = field(default_factory=list)
    views_rendered: int = 0
    skipped_views: list = field(default_factory=list)
    clip: tuple | None = None
    timings: dict = field(default_factory=dict)
    error: str = ""
    error_type: str = ""
    max_angle_deg: float | None = None
    cancelled: bool = False
    worker: str = ""
    peak_rss_bytes: int = 0


def _peak_rss_bytes() -> int:
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX: the report shows 0
        return 0
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024  # KiB on Linux


def worker_label() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _render(job, staging: Path, emit, cancel):
    """Run the job's recipe into ``staging``; returns the RecipeResult."""
    gen = run_recipe(job, out_dir=staging, write_views=job.output.views, cancel=cancel)

    def on_event(ev) -> None:
        if ev.stage == "views" and ev.payload is not None:
            emit(("view", job.name, ev.done, job.n_views))

    return drive(gen, on_event)


def _failure(job, err: BaseException, timings: dict) -> JobOutcome:
    if isinstance(err, Hol2LFDError):
        msg = str(err)
    else:  # a bug or an environment problem: keep the traceback's last lines
        tb = traceback.format_exception(type(err), err, err.__traceback__)
        msg = f"{type(err).__name__}: {err} [{''.join(tb[-3:]).strip()[-600:]}]"
    return JobOutcome(
        job.name,
        False,
        error=msg,
        error_type=type(err).__name__,
        max_angle_deg=getattr(err, "max_angle_deg", None),
        cancelled=isinstance(err, Cancelled),
        timings=timings,
        worker=worker_label(),
        peak_rss_bytes=_peak_rss_bytes(),
    )


def execute_job(
    job,
    out_dir: str | Path,
    *,
    on_event: Callable[[tuple], None] | None = None,
    cancel=None,
    ours: tuple[str, ...] = (),
    overwrite: bool = False,
) -> JobOutcome:
    """Render ``job`` into ``<out_dir>/<job.name>/`` and describe what was written.

    The job renders into a staging folder that replaces the job's folder at the end
    (:func:`hol2lfd_qt.app.outputs.staged_folder`): files there that the program did not
    make are kept, and a folder holding such files needs ``overwrite``.

    Parameters
    ----------
    job : Recipe
        With its files resolved.
    out_dir : path
        The batch's output folder.
    on_event : callable, optional
        Receives ``("view", name, done, total)`` as views complete, so a runner can
        forward per-job progress from another process.
    cancel : object with ``check()``, optional
        A :class:`~hol2lfd_qt.progress.CancelToken` or an event-backed equivalent.
    ours : tuple of str
        Files of the job's folder (relative to it) that an earlier run made (the manifest's).
    overwrite : bool
        Write into a job folder that holds other files.

    Returns
    -------
    JobOutcome
        Never raises for the job's own failure (KeyboardInterrupt and SystemExit pass).
    """

    out_dir = Path(out_dir)
    t0 = time.perf_counter()
    emit = on_event or (lambda ev: None)
    final = out_dir / job.name
    try:
        with staged_folder(final, ours=ours, overwrite=overwrite) as staging:
            result = _render(job, staging, emit, cancel)
            made = files_under(staging)
        outputs = describe_outputs(out_dir, final, files=made)
    except BaseException as err:  # a job's failure is data, never the batch's end
        if isinstance(err, KeyboardInterrupt | SystemExit):
            raise
        return _failure(job, err, {"total_s": time.perf_counter() - t0})
    timings = dict(result.timings)
    timings["total_s"] = time.perf_counter() - t0
    return JobOutcome(
        job.name,
        True,
        outputs=outputs,
        views_rendered=len(result.sweep.views),
        skipped_views=list(result.sweep.skipped),
        clip=tuple(float(c) for c in result.sweep.clip) if result.sweep.clip else None,
        timings=timings,
        worker=worker_label(),
        peak_rss_bytes=_peak_rss_bytes(),
    )
