"""Dask runner: ``scheduler="local"`` starts a :class:`distributed.LocalCluster`, any other
string is the address of an existing scheduler to join (``tcp://host:8786``).

One Dask task per job (the unit that pays: see docs/batch.md). Workers write their outputs
themselves, so with a remote cluster ``out_dir`` and the input files must be on a file
system every worker sees under the same path. Progress comes back over a
:class:`distributed.Queue`, cancellation goes out over a :class:`distributed.Event`.

Yields the same runner messages as :func:`hol2lfd_qt.batch.local.run_local`.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
import time
import uuid
from pathlib import Path

from hol2lfd_qt.batch.execute import JobOutcome, execute_job, worker_label
from hol2lfd_qt.batch.local import EventCancel, cpu_count
from hol2lfd_qt.errors import ParameterError


def _dask_task(job, out_dir: str, queue_name: str, event_name: str, ours=(), overwrite=False):
    from distributed import Event, Queue

    q = Queue(queue_name)
    q.put(("started", job.name, worker_label()))
    cancel = EventCancel(Event(event_name))
    outcome = execute_job(
        job, Path(out_dir), on_event=q.put, cancel=cancel, ours=ours, overwrite=overwrite
    )
    q.put(("outcome", outcome))  # kept by the scheduler even if this worker dies next
    return outcome


#: Where a local cluster listens: loopback only (scheduler, workers and their HTTP servers).
LOOPBACK = "127.0.0.1"


def dashboard_address(text: str | None) -> str | None:
    """The dashboard's ``host:port`` from ``--dashboard``: an empty host is loopback (never
    every interface, as Dask reads it); the port must be 0..65535.

    Raises
    ------
    ParameterError
        Naming ``--dashboard`` and what was expected.
    """
    if text is None:
        return None
    host, sep, port = str(text).strip().rpartition(":")
    host = host.strip("[]")
    bad_port = not sep or not port.isdigit() or not 0 <= int(port) <= 65535
    if bad_port or any(c.isspace() for c in host):
        raise ParameterError(
            f"expected HOST:PORT or :PORT (port 0..65535, e.g. 127.0.0.1:8787), got {text!r}",
            field="--dashboard",
        )
    host = host or LOOPBACK
    return f"[{host}]:{int(port)}" if ":" in host else f"{host}:{int(port)}"


def open_client(
    scheduler: str,
    *,
    workers: int | None = None,
    processes: bool = True,
    timeout_s: float = 30.0,
    dashboard: str | None = None,
):
    """(client, cluster or None) for ``scheduler`` ("local" or an address).

    A local cluster listens on loopback only, over TCP also with ``processes=False``
    (Dask's in-process transport would leave the workers' HTTP servers on every
    interface); its scheduler serves no dashboard unless ``dashboard`` gives an address
    (``"127.0.0.1:8787"``; only its own HTTP health routes, on a free loopback port).

    Parameters
    ----------
    scheduler : str
        ``"local"`` or the address of a running scheduler (``tcp://host:8786``).
    workers : int, optional
        Worker processes of a local cluster (default: the cores).
    processes : bool
        Local cluster: worker processes (True) or threads of this process.
    timeout_s : float
        Seconds to wait for a remote scheduler.
    dashboard : str, optional
        ``host:port`` of a local cluster's dashboard; None: no dashboard.

    Returns
    -------
    (Client, LocalCluster or None)

    Raises
    ------
    ParameterError
        The scheduler cannot be reached.
    """
    from distributed import Client, LocalCluster

    if scheduler == "local":
        n = workers or cpu_count()
        with _workers_ignore_sigint(processes):
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=processes,
                host=LOOPBACK,
                protocol="tcp://",
                dashboard_address=dashboard_address(dashboard) or f"{LOOPBACK}:0",
                scheduler_kwargs={"dashboard": dashboard is not None},
                worker_dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=timeout_s), None
    except (OSError, TimeoutError, ValueError) as err:
        raise ParameterError(
            f"cannot join the Dask scheduler at {scheduler!r} ({err})", field="scheduler"
        ) from err


def run_dask(
    jobs,
    out_dir,
    *,
    scheduler: str = "local",
    workers: int | None = None,
    cancel=None,
    processes: bool = True,
    poll_s: float = 0.1,
    owned: dict | None = None,
    overwrite: bool = False,
    dashboard: str | None = None,
):
    """Render ``jobs`` on Dask; yields runner messages. ``processes=False`` runs a local
    cluster's workers as threads of this process (fast to start, used by quick tests);
    ``dashboard`` is the address of a local cluster's dashboard (None: none)."""
    from distributed import Event, Queue

    jobs = list(jobs)
    if not jobs:
        return
    client, cluster = open_client(
        scheduler, workers=workers, processes=processes, dashboard=dashboard
    )
    tag = uuid.uuid4().hex[:8]
    qname, ename = f"hol2lfd-progress-{tag}", f"hol2lfd-cancel-{tag}"
    try:
        q = Queue(qname, client=client)
        ev = Event(ename, client=client)
        futures = {
            client.submit(
                _dask_task,
                job,
                str(out_dir),
                qname,
                ename,
                (owned or {}).get(job.name, ()),
                overwrite,
                key=f"hol2lfd-{job.name}-{tag}",
                pure=False,
                retries=0,
            ): job
            for job in jobs
        }
        pending = set(futures)
        cancelled = False
        reported: set[str] = set()  # jobs whose outcome came over the queue
        while pending:
            if cancel is not None and cancel.cancelled and not cancelled:
                cancelled = True
                ev.set()  # running and queued tasks end as cancelled at their next check
            if cancelled and not client.scheduler_info().get("workers"):
                for f in pending:  # no worker left to run them (a signal killed them)
                    f.cancel()
            yield from _drain(q, reported)
            finished = [f for f in pending if f.status in _ENDED]
            if any(f.status != "finished" for f in finished):
                yield from _drain(q, reported)  # an outcome sent just before a worker died
            for f in finished:
                pending.discard(f)
                if futures[f].name not in reported:
                    yield ("outcome", _outcome(f, futures[f], cancelled))
            if not finished:
                time.sleep(poll_s)
        yield from _drain(q, reported)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


_ENDED = ("finished", "error", "cancelled", "lost")


def _outcome(f, job, cancelled: bool):
    """The JobOutcome of an ended Dask future (never waits on a lost one)."""

    if f.status == "finished":
        return f.result()
    if f.status == "cancelled" or (cancelled and f.status == "lost"):
        msg = "cancelled before it finished"
        return JobOutcome(job.name, False, error=msg, error_type="Cancelled", cancelled=True)
    if f.status == "lost":
        msg = "the Dask worker holding it was lost"
        return JobOutcome(job.name, False, error=msg, error_type="WorkerLost")
    try:
        exc = f.exception(timeout=30)
    except TimeoutError as err:
        exc = err
    msg = f"Dask task failed: {type(exc).__name__}: {exc}"
    return JobOutcome(job.name, False, error=msg, error_type=type(exc).__name__)


@contextlib.contextmanager
def _workers_ignore_sigint(processes: bool):
    """Worker processes started meanwhile inherit SIGINT ignored: Ctrl-C reaches the
    whole process group, and the parent cancels the jobs through the Dask event."""
    if not processes or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _drain(q, reported: set):
    for m in q.get(batch=True):
        msg = tuple(m)
        if msg[0] == "outcome":
            if msg[1].name in reported:
                continue
            reported.add(msg[1].name)
        yield msg
