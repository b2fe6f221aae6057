"""Progress events and cancellation for long computations.

Every long computation (sweep, batch, SHT) is a generator that yields :class:`Progress`
events and *returns* its result (``StopIteration.value``). The CLI drives it with a progress
bar (:func:`drive`), the GUI from a worker thread. Cancellation is cooperative: the
computation calls ``cancel.check()`` between FFT steps, which raises
:class:`~hol2lfd_qt.errors.Cancelled`.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from typing import Any, TypeVar

from hol2lfd_qt.errors import Cancelled

T = TypeVar("T")


@dataclass(frozen=True)
class Progress:
    """One progress event.

    Parameters
    ----------
    stage : str
        The step ("load", "views", "quilt", "write", "send", "job", ...).
    done, total : int
        Units of the whole job done and to do.
    message : str
        One line for a status bar or log.
    payload : object, optional
        A finished item (e.g. the view that just completed) so the GUI can show it at once.
    """

    stage: str
    done: int
    total: int
    message: str = ""
    payload: Any = field(default=None, compare=False, repr=False)

    @property
    def fraction(self) -> float:
        """``done / total`` (0 when total is 0)."""
        return self.done / self.total if self.total else 0.0


class CancelToken:
    """A thread-safe cancellation flag shared between a worker and its controller."""

    def __init__(self) -> None:
        self._event = threading.Event()

    def cancel(self) -> None:
        """Ask the computation to stop (it raises at its next check)."""
        self._event.set()

    @property
    def cancelled(self) -> bool:
        """Whether :meth:`cancel` was called."""
        return self._event.is_set()

    def check(self) -> None:
        """Raise :class:`Cancelled` if cancellation was requested.

        Raises
        ------
        Cancelled
        """
        if self._event.is_set():
            raise Cancelled("cancelled by the user")


def check(cancel: CancelToken | None) -> None:
    """``cancel.check()`` that accepts ``None``."""
    if cancel is not None:
        cancel.check()


ProgressGen = Generator[Progress, None, T]


def drive(gen: ProgressGen[T], on_progress: Callable[[Progress], None] | None = None) -> T:
    """Run a progress generator to completion and return its result.

    Parameters
    ----------
    gen : generator of Progress
        Returns its result (``StopIteration.value``).
    on_progress : callable, optional
        Called with every event.

    Returns
    -------
    object
        The generator's result.
    """
    while True:
        try:
            ev = next(gen)
        except StopIteration as stop:
            return stop.value
        if on_progress is not None:
            on_progress(ev)


def relay(
    gen: ProgressGen[T],
    event: Callable[[Progress], Progress | None] | None = None,
    *,
    cancel: CancelToken | None = None,
) -> ProgressGen[T]:
    """Drive the sub-generator ``gen`` from inside another generator, relaying its
    progress: ``result = yield from relay(gen, event, cancel=cancel)``.

    Each event of ``gen`` is passed to ``event`` and what that returns is yielded (the
    event itself without ``event``; nothing when it returns ``None``); ``cancel`` is
    checked after each. Returns ``gen``'s result.

    Parameters
    ----------
    gen : generator of Progress
        The sub-computation.
    event : callable, optional
        Maps a sub-event to the event to yield (or ``None`` to swallow it).
    cancel : CancelToken, optional
        Checked after every sub-event.

    Returns
    -------
    object
        ``gen``'s result.

    Examples
    --------
    >>> def inner():
    ...     yield Progress("fft", 1, 2)
    ...     return "done"
    >>> def outer():
    ...     return (yield from relay(inner(), lambda ev: Progress("view", ev.done, 4)))
    >>> events = []
    >>> drive(outer(), events.append), [e.stage for e in events]
    ('done', ['view'])
    """
    while True:
        try:
            ev = next(gen)
        except StopIteration as stop:
            return stop.value
        check(cancel)
        out = ev if event is None else event(ev)
        if out is not None:
            yield out


class TerminalBar:
    """A small tqdm-style progress bar on stderr (only when stderr is a TTY).

    Parameters
    ----------
    label : str
        Shown before the bar.
    stream : file, optional
        Default ``sys.stderr``.
    width : int
        Bar width in characters.
    """

    def __init__(self, label: str = "", stream=None, width: int = 30):
        self.stream = stream or sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.label = label
        self.width = width
        self.t0 = time.perf_counter()
        self._last = 0.0

    def __call__(self, ev: Progress) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if ev.done < ev.total and now - self._last < 0.1:
            return
        self._last = now
        frac = ev.fraction
        n = int(frac * self.width)
        el = now - self.t0
        eta = el / frac - el if frac > 0 else 0.0
        bar = "#" * n + "-" * (self.width - n)
        msg = f"\r{self.label} [{bar}] {ev.done}/{ev.total} {el:5.1f}s eta {eta:5.1f}s {ev.message[:40]:<40}"
        self.stream.write(msg)
        if ev.done >= ev.total:
            self.stream.write("\n")
        self.stream.flush()
