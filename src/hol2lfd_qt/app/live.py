"""The live quilt: parameter sets in, quilts on a display out, the newest change winning.

A :class:`LiveSession` takes successive parameter sets (a whole :class:`Recipe` with
:meth:`LiveSession.submit`, or one change ``name=value`` with
:meth:`LiveSession.change`), re-renders the quilt in one background thread and shows it
on a display (:class:`~hol2lfd_qt.app.live_display.LiveSink`: the HoloPlay Service, the
Bridge, the driverless window, a mock, anything with ``show``/``send``) progressively: a
coarse quilt first, then the full one (:mod:`hol2lfd_qt.app.live_render` says which view
is in which tile, and what "coarse" is). A newer change cancels the render in flight
(:class:`~hol2lfd_qt.progress.CancelToken`); a superseded change never shows a quilt
after a newer change has started. Nothing is written to the user's folders.

What happens is told as :class:`LiveEvent` s, in order: ``coarse`` and ``full`` (shown),
``cancelled`` (superseded before its full quilt), ``error`` (one line; the session goes
on). They go to ``on_event`` (called in one of the session's two threads, one event at
a time) and to a queue read with :meth:`LiveSession.next_event` /
:meth:`LiveSession.wait` / :meth:`LiveSession.events`.

Changes (:func:`parse_change`): any sweep parameter of the table
(:data:`hol2lfd_qt.app.fields.SWEEP_FIELDS`: ``distance_m=0.0012``,
``h_range_deg=-15,15``, ``aperture_deg=4``, ``view=orthographic``, ``cols=8``…), and
``colour=rgb|R|G|B``, ``fit=letterbox|crop``, ``focus=F``, ``zoom=Z`` (the display's
focus and zoom, carried in the Bridge quilt file's name).
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import wait as futures_wait
from dataclasses import dataclass, field, replace
from typing import Any

from hol2lfd_qt.app import loading
from hol2lfd_qt.app.device_quilt import display_info, for_display
from hol2lfd_qt.app.fields import FIELDS, SWEEP_FIELDS
from hol2lfd_qt.app.live_display import LiveSink, encode_stored_png
from hol2lfd_qt.app.live_render import (
    COARSE_SCALE,
    COARSE_VIEWS,
    LiveQuilt,
    LiveRenderer,
    coarse_indices,
)
from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.errors import Cancelled, Hol2LFDError, ParameterError
from hol2lfd_qt.progress import CancelToken

__all__ = [
    "CHANGE_NAMES",
    "COARSE_SCALE",
    "COARSE_VIEWS",
    "LiveEvent",
    "LiveQuilt",
    "LiveRenderer",
    "LiveSession",
    "LiveSink",
    "apply_change",
    "coarse_indices",
    "encode_stored_png",
    "parse_change",
]

log = logging.getLogger(__name__)
_SWEEP_NAMES = tuple(f.name for f in SWEEP_FIELDS)
_OTHER = {"colour": ("rgb", "R", "G", "B"), "fit": ("letterbox", "crop")}
_DISPLAY = ("focus", "zoom")
#: Every name a change may set.
CHANGE_NAMES = (*_SWEEP_NAMES, *_OTHER, *_DISPLAY)
_TRUE, _FALSE = ("true", "on", "yes", "1"), ("false", "off", "no", "0")


def _value(name: str, text: str) -> Any:
    """The text of one change as its field's kind (ValueError when it is not one)."""
    if name in _OTHER or name in _DISPLAY:
        return text if name in _OTHER else float(text)
    kind = FIELDS[name].kind
    if kind == "float":
        return float(text)
    if kind == "int":
        return int(text)
    if kind == "bool":
        low = text.lower()
        if low not in (*_TRUE, *_FALSE):
            raise ValueError(text)
        return low in _TRUE
    if kind == "pair":
        parts = [p for p in text.strip("[]() ").replace(" ", ",").split(",") if p]
        if len(parts) != 2:
            raise ValueError(text)
        return (float(parts[0]), float(parts[1]))
    return text


def parse_change(line: str) -> tuple[str, Any] | None:
    """One change ``name=value`` as ``(name, checked value)``; None for a blank line or a
    ``#`` comment.

    Parameters
    ----------
    line : str
        ``name=value`` (``name`` one of :data:`CHANGE_NAMES`; ``color`` is read as
        ``colour``; a pair as ``a,b``; a switch as true/false/on/off).

    Returns
    -------
    (str, object) or None
        The name and its value as the table keeps it.

    >>> parse_change("h_range_deg=-15,15"), parse_change("  # note")
    (('h_range_deg', (-15.0, 15.0)), None)

    Raises
    ------
    ParameterError
        One line naming the field: an unknown name, no ``=``, a value of the wrong kind
        or out of the table's bounds.
    """
    text = line.strip()
    if not text or text.startswith("#"):
        return None
    name, sep, raw = (s.strip() for s in text.partition("="))
    name = "colour" if name == "color" else name
    if not sep or name not in CHANGE_NAMES:
        what = f"{name[:40]!r}" if sep else f"{text[:40]!r} (expected name=value)"
        plain = sep and name.isidentifier()  # named after the field only when it reads as one
        raise ParameterError(
            f"unknown change {what}; expected one of {', '.join(CHANGE_NAMES)}",
            field=name[:40] if plain else "change",
        )
    try:
        value = _value(name, raw)
    except ValueError:
        value = raw  # the field's check names what it expected
    if name in _OTHER:
        if value not in _OTHER[name]:
            raise ParameterError(
                f"expected one of {', '.join(_OTHER[name])}, got {raw[:40]!r}", field=name
            )
        return name, value
    if name in _DISPLAY:
        if isinstance(value, str) or value != value or abs(value) > 1e6:
            raise ParameterError(f"expected a number, got {raw[:40]!r}", field=name)
        return name, value
    return name, FIELDS[name].check(value)


def apply_change(recipe: Recipe, name: str, value: Any) -> Recipe:
    """``recipe`` with one checked change (:func:`parse_change`); display settings
    (``focus``, ``zoom``) leave it as it is.

    Parameters
    ----------
    recipe : Recipe
    name : str
    value : object
        From :func:`parse_change`.

    Returns
    -------
    Recipe

    Raises
    ------
    ParameterError
        The changed recipe is not valid (naming ``name``).
    """
    try:
        if name in _SWEEP_NAMES:
            return recipe.with_sweep(**{name: value})
        if name == "colour":
            return recipe.replace(colour=value)
        if name == "fit":
            return recipe.replace(quilt=replace(recipe.quilt, fit=value))
    except ParameterError:
        raise
    except Hol2LFDError as err:
        raise ParameterError(str(err), field=name) from err
    return recipe


@dataclass(frozen=True)
class LiveEvent:
    """What a live session did.

    Parameters
    ----------
    kind : str
        ``coarse`` / ``full`` (that quilt is shown), ``cancelled`` (a newer change came
        before the full quilt), ``error`` (the change could not be shown; ``message``
        says why in one line).
    change : int
        The change's number (:meth:`LiveSession.submit` returned it).
    recipe : Recipe
        The parameter set of the change.
    quilt : LiveQuilt or None
        The quilt shown (coarse, full).
    seconds : float
        From the change's submission to this event.
    message : str
        One line.
    label : str
        The change as given (:meth:`LiveSession.change`'s line, :meth:`LiveSession.submit`'s
        ``label``).
    """

    kind: str
    change: int
    recipe: Recipe
    quilt: LiveQuilt | None = None
    seconds: float = 0.0
    message: str = ""
    label: str = ""


@dataclass
class _Pending:
    change: int
    recipe: Recipe
    submitted: float
    display: dict = field(default_factory=dict)
    label: str = ""

    def event(self, kind: str, quilt=None, seconds: float = 0.0, message: str = "") -> LiveEvent:
        return LiveEvent(kind, self.change, self.recipe, quilt, seconds, message, self.label)


class LiveSession:
    """A live quilt on one display (see the module docstring).

    Parameters
    ----------
    recipe : Recipe
        The first parameter set (also the hologram's source; not rendered until
        :meth:`submit`).
    display : object
        A ``hol2lfd_qt.lgp`` display or anything with ``show``/``send`` (wrapped in a
        :class:`LiveSink`); the caller closes it.
    hologram : Hologram, optional
        Already loaded; default: read from the recipe's files on the first change.
    data_dir : path, optional
        Folder of the recipe's dataset files.
    coarse_views : int
        Distinct views of the coarse quilt (0: full quilts only).
    coarse_scale : int
        The coarse quilt is this many times smaller each way (1: full-size tiles); it is
        shown while the full quilt computes.
    exact : bool
        Every full quilt the batch quilt's bytes (default); False keeps the perspective
        engine across angle changes too (faster, within the fast engine's tolerance;
        :meth:`LiveRenderer.engine`).
    on_event : callable, optional
        Called with each :class:`LiveEvent`, in one of the session's threads (the
        render's, or the one showing the coarse quilt), one at a time, in order.
    on_progress : callable, optional
        ``on_progress(change, done, total)`` as the full quilt's views are computed, in
        the render's thread (a window shows it while a large hologram's full quilt
        takes seconds); not an event, so the events stay coarse/full/cancelled/error.
    """

    def __init__(
        self,
        recipe: Recipe,
        display,
        *,
        hologram=None,
        data_dir=None,
        coarse_views: int = COARSE_VIEWS,
        coarse_scale: int = COARSE_SCALE,
        exact: bool = True,
        on_event=None,
        on_progress=None,
    ):
        self.sink = display if isinstance(display, LiveSink) else LiveSink(display)
        self.device_info = display_info(self.sink)  # its reported quilt is rendered for
        self.recipe = for_display(recipe, self.device_info)[0]
        self.hologram = hologram
        self.data_dir = data_dir
        self.coarse_views = coarse_views
        self.coarse_scale = coarse_scale
        self.exact = exact
        self._shower = ThreadPoolExecutor(1, thread_name_prefix="hol2lfd-live-show")
        self.on_event = on_event
        self.on_progress = on_progress
        self.renderer: LiveRenderer | None = None
        self._display: dict = {}
        self._queue: queue.Queue[LiveEvent] = queue.Queue()
        self._cond = threading.Condition()
        self._pending: _Pending | None = None
        self._dropped: list[_Pending] = []
        self._token: CancelToken | None = None
        self._count = 0
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="hol2lfd-live", daemon=True)
        self._thread.start()

    # -- the controller's side ------------------------------------------------------------
    def submit(self, recipe: Recipe | None = None, *, label: str = "") -> int:
        """Render ``recipe`` (default: the current one) next, cancelling the render in
        flight; returns the change's number (``label`` goes into its events).

        Parameters
        ----------
        recipe : Recipe, optional
        label : str

        Returns
        -------
        int
        """
        with self._cond:
            if self._closed:
                raise ParameterError("the live session is closed", field="live")
            if recipe is not None:
                self.recipe = for_display(recipe, self.device_info)[0]
            self._count += 1
            if self._pending is not None:  # never started: told by the thread, in order
                self._dropped.append(self._pending)
            self._pending = _Pending(
                self._count, self.recipe, time.perf_counter(), dict(self._display), label
            )
            if self._token is not None:
                self._token.cancel()
            self._cond.notify_all()
            return self._count

    def change(self, line: str) -> int | None:
        """Apply one change ``name=value`` to the current recipe and :meth:`submit` it;
        None (nothing submitted) for a blank or comment line.

        Parameters
        ----------
        line : str

        Returns
        -------
        int or None

        Raises
        ------
        ParameterError
            One line naming the field (the session goes on as it was).
        """
        parsed = parse_change(line)
        if parsed is None:
            return None
        name, value = parsed
        recipe = apply_change(self.recipe, name, value)
        if name in _DISPLAY:
            self._display[name] = value
        return self.submit(recipe, label=line.strip())

    def next_event(self, timeout: float | None = None) -> LiveEvent | None:
        """The next event (in order), None after ``timeout`` seconds without one.

        Parameters
        ----------
        timeout : float, optional

        Returns
        -------
        LiveEvent or None
        """
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def events(self, poll_s: float = 0.2):
        """Generator of the events in order, ending once the session is closed and they
        are all given (for a superqt ``thread_worker``: each one ``yielded``).

        Parameters
        ----------
        poll_s : float
            How often the end is looked for while no event comes, seconds.

        Yields
        ------
        LiveEvent
        """
        while True:
            ev = self.next_event(poll_s)
            if ev is not None:
                yield ev
            elif self.closed and self._queue.empty():
                return

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed

    def wait(self, change: int, timeout: float | None = None) -> list[LiveEvent]:
        """The events up to ``change``'s last one (full, cancelled or error), in order;
        what arrived so far if ``timeout`` passes first.

        Parameters
        ----------
        change : int
        timeout : float, optional

        Returns
        -------
        list of LiveEvent
        """
        out: list[LiveEvent] = []
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            ev = self.next_event(left)
            if ev is None:
                return out
            out.append(ev)
            if ev.change >= change and ev.kind != "coarse":
                return out

    def close(self) -> None:
        """Cancel the render in flight, stop the thread, remove the temporary files."""
        with self._cond:
            self._closed = True
            if self._token is not None:
                self._token.cancel()
            self._cond.notify_all()
        self._thread.join()
        self._shower.shutdown(wait=True)
        if self.renderer is not None:
            self.renderer.close()
        self.sink.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the session's thread -------------------------------------------------------------
    def _emit(self, ev: LiveEvent) -> None:
        self._queue.put(ev)
        if self.on_event is not None:
            try:
                self.on_event(ev)
            except Exception:  # a sink's callback must not stop the session
                log.exception("live event callback failed")

    def _take(self) -> tuple[_Pending, CancelToken] | None:
        with self._cond:
            while self._pending is None and not self._closed:
                self._cond.wait()
            dropped, self._dropped = self._dropped, []
            job, self._pending = self._pending, None
            self._token = CancelToken()
        for old in dropped:
            self._emit(old.event("cancelled", message="superseded"))
        if self._closed:
            if job is not None:
                self._emit(job.event("cancelled", message="closed"))
            return None
        return job, self._token

    def _run(self) -> None:
        while (taken := self._take()) is not None:
            job, token = taken
            try:
                self._render(job, token)
            except Cancelled:
                self._emit(job.event("cancelled", seconds=self._since(job)))
            except Hol2LFDError as err:
                self._emit(job.event("error", message=str(err)))
            except Exception as err:  # noqa: BLE001 - reported as one line, the session goes on
                log.exception("live render failed")
                self._emit(job.event("error", message=f"{type(err).__name__}: {err}"))

    @staticmethod
    def _since(job: _Pending) -> float:
        return time.perf_counter() - job.submitted

    def _render(self, job: _Pending, token: CancelToken) -> None:
        if self.renderer is None:
            if self.hologram is None:
                self.hologram = loading.load_hologram(job.recipe, self.data_dir)
            token.check()
            self.renderer = LiveRenderer(
                self.hologram,
                coarse_views=self.coarse_views,
                coarse_scale=self.coarse_scale,
                exact=self.exact,
                device_info=self.device_info,
            )
        self.sink.focus = job.display.get("focus", self.sink.focus)
        self.sink.zoom = job.display.get("zoom", self.sink.zoom)
        pending = None  # the coarse quilt being shown while the full one computes
        try:
            for lq in self.renderer.render(job.recipe, token, self._progress_of(job)):
                token.check()
                if lq.kind == "coarse":
                    pending = self._shower.submit(self._show, job, lq, token)
                    continue
                if pending is not None:
                    pending.result()  # shown first (its error raises here)
                    pending = None
                token.check()
                self._show(job, lq, token)
        finally:
            if pending is not None:  # its event comes before this change's last one
                futures_wait([pending])

    def _progress_of(self, job: _Pending):
        """The renderer's ``on_view`` for ``job`` (None without ``on_progress``)."""
        if self.on_progress is None:
            return None

        def tell(done: int, total: int) -> None:
            try:
                self.on_progress(job.change, done, total)
            except Exception:  # a window's callback must not stop the session
                log.exception("live progress callback failed")

        return tell

    def _show(self, job: _Pending, lq: LiveQuilt, token: CancelToken) -> None:
        """Show one quilt and tell it (nothing when the change was superseded first)."""
        if token.cancelled:
            return
        t0 = time.perf_counter()
        self.sink.show(lq.quilt, lq.layout)
        lq.timings["show_s"] = time.perf_counter() - t0
        self._emit(job.event(lq.kind, lq, self._since(job), lq.note))
