"""Run compute functions off the GUI thread with superqt's workers.

A compute function is either a generator of :class:`~hol2lfd_qt.progress.Progress` events
that ``return`` s its result (sweep, batch, SHT views), run by superqt's
:class:`~superqt.utils.GeneratorWorker`, or a plain function (load, one preview view), run
by its :class:`~superqt.utils.FunctionWorker`. The contract is superqt's: ``yielded``
relays each event, ``returned`` the result, ``errored`` an exception (never swallowed),
``warned`` a warning raised in the thread, ``finished`` comes last; :meth:`quit` stops a
generator between two yields.

What this module adds: :meth:`Job.quit` also cancels the
:class:`~hol2lfd_qt.progress.CancelToken` the caller handed to the function as its own
``cancel=`` argument (the engines check it between FFT steps, so a long view stops
without waiting for its yield); a stopped job raises
:class:`~hol2lfd_qt.errors.Cancelled` through ``errored`` (a function job has no
``aborted`` signal), and a stopped generator is closed (its ``finally`` blocks run: no
half-written file). ``outcome`` says how it ended.
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable

from PySide6.QtCore import QObject, QThreadPool
from superqt.utils import FunctionWorker, GeneratorWorker

from hol2lfd_qt.errors import Cancelled
from hol2lfd_qt.progress import CancelToken

log = logging.getLogger("hol2lfd_qt.gui")
#: threads of the pool the workers run on: a sweep, a preview and the look-around at once
#: even on a two-core machine (Qt's default is one thread per core)
MIN_THREADS = 8


class _Job:
    """What both kinds of job add to superqt's worker (see the module docstring)."""

    name: str = "work"
    token: CancelToken | None = None
    outcome: str | None = None  # "result" | "error" | "cancelled" once finished

    def _setup(self, func: Callable, name: str, kwargs: dict) -> None:
        self.name = name or getattr(func, "__name__", "work")
        cancel = kwargs.get("cancel")
        self.token = cancel if isinstance(cancel, CancelToken) else None

    def quit(self) -> None:
        """Stop: between yields, and at the function's next check of its token."""
        super().quit()
        if self.token is not None:
            self.token.cancel()

    cancel = quit  # the pages' word for it

    def work(self):
        try:
            out = super().work()
            if isinstance(out, Exception):
                raise out
            if inspect.isgenerator(out):
                raise TypeError(f"{self.name}: a generator needs a generator function")
            if self.abort_requested:
                raise Cancelled("cancelled by the user")
        except Cancelled:
            self.outcome = "cancelled"
            raise
        except Exception:
            self.outcome = "error"
            raise
        self.outcome = "result"
        return out


class GeneratorJob(_Job, GeneratorWorker):
    """A generator function in a worker: ``yielded`` relays each Progress event."""

    def __init__(self, func: Callable, *args, name: str = "", **kwargs):
        self._setup(func, name, kwargs)
        super().__init__(func, *args, **kwargs)

    def work(self):
        try:
            return super().work()
        finally:
            if self.abort_requested:
                self._gen.close()  # its clean-up runs now, in this thread


class FunctionJob(_Job, FunctionWorker):
    """A plain function in a worker."""

    def __init__(self, func: Callable, *args, name: str = "", **kwargs):
        self._setup(func, name, kwargs)
        super().__init__(func, *args, **kwargs)


Job = GeneratorJob | FunctionJob


def make_job(func: Callable, *args, name: str = "", **kwargs) -> Job:
    """``func(*args, **kwargs)`` as the job that fits it (not started): a
    :class:`GeneratorJob` for a generator function, else a :class:`FunctionJob`. Pass a
    :class:`~hol2lfd_qt.progress.CancelToken` as ``cancel=`` where ``func`` takes one: Cancel
    then stops it between FFT steps too."""
    cls = GeneratorJob if inspect.isgeneratorfunction(func) else FunctionJob
    return cls(func, *args, name=name, **kwargs)


class WorkerPool(QObject):
    """Starts jobs and keeps them referenced until they finish; stops them on shutdown.

    After :meth:`shutdown` the pool starts nothing (a page finishing its last job while the
    window closes must not start another one).
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        self._jobs: set = set()
        self.closed = False
        threads = QThreadPool.globalInstance()
        threads.setMaxThreadCount(max(threads.maxThreadCount(), MIN_THREADS))

    def start(self, worker: Job) -> Job:
        if self.closed:
            log.info("not starting %s: the window is closing", worker.name)
            return worker
        self._jobs.add(worker)
        worker.finished.connect(lambda w=worker: self._jobs.discard(w))
        worker.start()
        return worker

    @property
    def running(self) -> list:
        """The jobs started and not yet finished."""
        return [w for w in self._jobs if w.outcome is None]

    def shutdown(self, timeout_ms: int = 10000) -> None:
        """Stop every job and wait for them (each stops at its next FFT step)."""
        self.closed = True
        for w in list(self._jobs):
            w.quit()
        if self._jobs and not QThreadPool.globalInstance().waitForDone(timeout_ms):
            log.warning("jobs still running after %d ms: %s", timeout_ms,
                        ", ".join(w.name for w in self._jobs))  # fmt: skip
