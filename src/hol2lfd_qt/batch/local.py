"""Local runner: a process pool sized to the machine, with the ``spawn`` start method.

``spawn`` because the driving process may hold Qt, NNG and FFT threads, which a ``fork``
would copy in an undefined state. Workers send progress back over a multiprocessing
queue and watch a shared event for cancellation (checked between FFT steps by the sweep).

:func:`run_local` is a generator of runner messages (consumed by
:func:`hol2lfd_qt.batch.run_batch`)::

    ("started", job_name, worker)       a worker took the job
    ("view", job_name, done, total)     one more view of that job finished
    ("outcome", JobOutcome)             the job ended (ok, failed or cancelled)
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_mod
import signal
import sys
import threading
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from hol2lfd_qt.app.outputs import clean_stale, restore_stale_old
from hol2lfd_qt.app.sources import open_source
from hol2lfd_qt.batch.execute import JobOutcome, execute_job, worker_label
from hol2lfd_qt.errors import Cancelled, HologramFileError
from hol2lfd_qt.hologram import memory_needed
from hol2lfd_qt.io.exr import read_exr_info

#: Memory headroom factor over the estimate of one job's peak.
_MEM_MARGIN = 1.5

_queue = None
_event = None
_terminated = False


class EventCancel:
    """A cancel token backed by a multiprocessing (or Dask) event: ``check()`` raises.

    In a pool worker it also reads the worker's own flag, set by SIGTERM (e.g. a signal to
    the whole process group), so that a terminated worker stops its job at the next FFT
    step and cleans up like a cancelled one.
    """

    def __init__(self, event):
        self._event = event

    @property
    def cancelled(self) -> bool:
        return _terminated or bool(self._event.is_set())

    def check(self) -> None:
        if self.cancelled:
            raise Cancelled("cancelled by the user")


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def job_memory_bytes(job) -> int:
    """Estimated peak memory of rendering ``job`` (from its EXR header; 0 if unreadable):
    the reconstruction's work arrays plus the views the sweep result holds (images only;
    beyond 2 GiB they go to temporary files, see optics.sweep)."""

    files = job.hologram_files()
    try:
        if len(files) == 1:  # one hologram file: its header through app.sources
            h, w, c = open_source(files[0], variable=job.variable or None).shape
        else:
            info = read_exr_info(files[0])
            h, w, c = info.height, info.width, len(info.channels)
    except HologramFileError:  # reported as that job's failure when it runs
        return 0
    m = memory_needed(
        (h, w),
        c,
        zero_pad=job.config.zero_pad,
        n_views=job.n_views,
    )
    return int(max(m["load_peak"], m["sweep"]))


def default_workers(jobs, *, available_bytes: int | None = None) -> int:
    """Workers for ``jobs`` on this machine: no more than the cores, the jobs, and what the
    available memory holds at the largest job's estimated peak (× 1.5); at least 1."""
    jobs = list(jobs)
    if not jobs:
        return 1
    if available_bytes is None:
        import psutil

        available_bytes = psutil.virtual_memory().available
    per_job = max(job_memory_bytes(j) for j in jobs) * _MEM_MARGIN
    by_mem = int(available_bytes // per_job) if per_job > 0 else len(jobs)
    return max(1, min(cpu_count(), len(jobs), by_mem))


def _on_sigterm(signum, frame) -> None:
    global _terminated
    _terminated = True  # read by EventCancel between FFT steps (no lock taken here)


def _die_with_parent(parent: int) -> None:
    """Ask Linux to kill this worker when its parent dies (no orphans; the next run
    removes the staging folder it leaves)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before the call
        os._exit(1)


#: The signals a worker holds back until its handlers are set.
_HELD = frozenset({signal.SIGINT, signal.SIGTERM})


@contextlib.contextmanager
def _signals_held():
    """Block SIGINT and SIGTERM while the pool's workers are started (main thread).

    A started process inherits the blocked set: a worker interrupted before its
    initializer ran would print a KeyboardInterrupt traceback from its imports (a Ctrl-C
    reaches the whole process group) or die of SIGTERM. Here they wait until the
    worker's handlers are set (:func:`_pool_init`); in the parent, one that arrived
    meanwhile is delivered when the block ends (the run is cancelled as usual).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _pool_init(q, ev, fft_workers: int, parent: int) -> None:
    global _queue, _event
    _queue, _event = q, ev
    # Progress only: a worker that exits must not wait to flush it into a pipe that the
    # parent has stopped reading (an interrupted parent would wait for it for ever).
    q.cancel_join_thread()
    # Ctrl-C reaches the whole process group: the parent cancels through ``ev``. Both
    # signals were blocked since the worker's start (:func:`_signals_held`): a SIGINT
    # meanwhile is dropped with SIG_IGN, a SIGTERM is delivered to the handler now.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_sigterm)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)
    _die_with_parent(parent)
    # Divide the cores between the pool's processes instead of each FFT using all of them.
    os.environ.setdefault("HOL2LFD_FFT_WORKERS", str(fft_workers))


def _pool_run(job, out_dir: str, ours: tuple = (), overwrite: bool = False):
    _queue.put(("started", job.name, worker_label()))
    return execute_job(
        job,
        Path(out_dir),
        on_event=_queue.put,
        cancel=EventCancel(_event),
        ours=ours,
        overwrite=overwrite,
    )


def _fft_share(workers: int) -> int:
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, cores // max(1, workers))


def run_local(
    jobs,
    out_dir,
    *,
    workers: int | None = None,
    cancel=None,
    poll_s: float = 0.1,
    owned: dict | None = None,
    overwrite: bool = False,
):
    """Render ``jobs`` in a spawn process pool; yields runner messages (module docstring).

    ``owned`` maps a job name to the files of its folder an earlier run made, and
    ``overwrite`` lets a job write into a folder holding other files (see
    :func:`hol2lfd_qt.batch.execute.execute_job`)."""

    jobs = list(jobs)
    if not jobs:
        return
    workers = workers or default_workers(jobs)
    ctx = mp.get_context("spawn")
    q, ev = ctx.Queue(), ctx.Event()
    owned = owned or {}
    with _signals_held():  # the workers start (in submit) with SIGINT/SIGTERM blocked
        pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=ctx,
            initializer=_pool_init,
            initargs=(q, ev, _fft_share(workers), os.getpid()),
        )
        futures = {
            pool.submit(_pool_run, job, str(out_dir), owned.get(job.name, ()), overwrite): job
            for job in jobs
        }
    pending = set(futures)
    finished = False
    try:
        yield from _watch(futures, pending, q, ev, cancel, poll_s)
        finished = True
    finally:
        try:
            if finished:
                pool.shutdown(wait=True)
        except BaseException:  # a second signal while waiting for the workers
            finished = False
            raise
        finally:
            if not finished:  # interrupted, or the consumer stopped early: stop them now
                _stop_pool(pool, ev, pending, jobs, Path(out_dir))
            q.close()
            q.cancel_join_thread()


def _cancelled_outcome(job):
    return JobOutcome(
        job.name, False, error="cancelled before it started", error_type="Cancelled", cancelled=True
    )


def _result(f, job):
    """The JobOutcome of a finished future (a dead worker or a pickling problem is data)."""

    try:
        return f.result()
    except BrokenProcessPool as err:
        msg = f"worker process died ({err}); out of memory?"
        return JobOutcome(job.name, False, error=msg, error_type="BrokenProcessPool")
    except Exception as err:  # pickling problems and the like
        msg = f"{type(err).__name__}: {err}"
        return JobOutcome(job.name, False, error=msg, error_type=type(err).__name__)


def _watch(futures, pending, q, ev, cancel, poll_s):
    """Yield progress and outcomes until every future is done (``pending`` shrinks)."""
    cancelled = False
    while pending:
        if cancel is not None and cancel.cancelled and not cancelled:
            cancelled = True
            ev.set()
            for f in pending:
                f.cancel()
        done, _ = wait(pending, timeout=poll_s, return_when=FIRST_COMPLETED)
        pending.difference_update(done)
        yield from _drain(q)
        for f in done:
            job = futures[f]
            yield ("outcome", _cancelled_outcome(job) if f.cancelled() else _result(f, job))
    yield from _drain(q)


def _stop_pool(pool, ev, pending, jobs, out_dir: Path) -> None:
    """Stop the pool at once: kill its workers, then tidy their staging folders."""

    ev.set()
    for f in pending:
        f.cancel()
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        p.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.join(timeout=10)
    for job in jobs:
        restore_stale_old(out_dir, job.name)
        clean_stale(out_dir, job.name)


def _drain(q):
    while True:
        try:
            msg = q.get_nowait()
        except queue_mod.Empty:
            return
        except (OSError, ValueError):  # pragma: no cover - queue closed
            return
        yield msg
