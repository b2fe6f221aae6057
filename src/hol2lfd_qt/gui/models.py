"""Qt-free models behind the main window (napari style: the views subscribe to events).

:class:`SessionModel` holds the state of one researcher's session: the recipe's parts (the
input files, the NRSH config, the sweep, the colour, the display model) in one evented
:class:`~hol2lfd_qt.gui.recipe_state.RecipeState` whose ``recipe()`` is the Recipe the CLI
and batch run, the loaded :class:`~hol2lfd_qt.hologram.Hologram`, the last complete
sweep result, the quilts made so far (each its own named
:class:`QuiltItem`), the display calibration and the one :class:`Status` that the status
bar, the page banners and the Log all show. Pages edit it through its methods and
subscribe to its typed psygnal :class:`SessionEvents`; pages never call each other or the
main window (navigation is the window's, on the pages' Qt signals). Nothing
here imports Qt, so the model is testable without a display.

Also here: small display helpers (dataset card text, the hologram thumbnail, byte
formatting, word-boundary eliding) and the adapters between the batch runner and its page.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from psygnal import Signal, SignalGroup

from hol2lfd_qt.app import layout_for
from hol2lfd_qt.app.pipeline import select_colour
from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.gui.recipe_state import RecipeState
from hol2lfd_qt.hologram import memory_needed
from hol2lfd_qt.lgp.models import get_model

if TYPE_CHECKING:
    from hol2lfd_qt.app.focus import FocusResult
    from hol2lfd_qt.app.presets import Preset
    from hol2lfd_qt.app.quilts import QuiltLayout
    from hol2lfd_qt.app.recipe import Recipe
    from hol2lfd_qt.app.views import SweepCheck, SweepParams, SweepResult
    from hol2lfd_qt.hologram import Hologram
    from hol2lfd_qt.io.nrsh_config import NRSHConfig
    from hol2lfd_qt.lgp.calibration import Calibration

#: the states of the one status model
STATES = ("idle", "running", "done", "error")


class SessionEvents(SignalGroup):
    """The typed events of a :class:`SessionModel` (psygnal signals; ``model.events.quilt
    .connect(callback)``, or ``model.on("quilt", callback)``). Each carries what changed.
    The recipe's parts have their own, per field: ``model.state.events`` (RecipeState)."""

    preset = Signal(object)  # (Preset | None)   a preset was chosen (its files found)
    hologram = Signal(object)  # (Hologram | None) a hologram was loaded
    check = Signal(object)  # (SweepCheck)      the sweep was checked against the hologram
    validity = Signal(bool, str)  # (ok, message) whether the sweep can run, and why not
    result = Signal(object)  # (SweepResult | None) the last complete sweep
    quilts = Signal(object)  # (list[QuiltItem]) a quilt item was added, replaced or renamed
    quilt = Signal(object)  # (ndarray | None)  the selected quilt changed
    calibration = Signal(object)  # (Calibration | None) the display's calibration
    device = Signal(object)  # (str | None)      the display's model key changed
    focus = Signal(object)  # (FocusResult)     an autofocus finished
    data_dir = Signal(object)  # (Path | None)   the data folder setting changed
    status = Signal(object)  # (Status)          the session's state changed
    log = Signal(object)  # (LogLine)            a line for the Log page
    error = Signal(str, object)  # (where, exception) an error was reported


#: every event a SessionModel emits
EVENTS = tuple(SessionEvents._psygnal_signals)


@dataclass(frozen=True)
class Status:
    """The session's state: ``idle``, ``running`` (with ``fraction``), ``done`` or ``error``.

    ``page`` is the page whose job it is (its banner shows it), ``job`` what runs
    ("sweep", "load", ...), ``time`` when the state was entered (``time.time()``).
    """

    state: str = "idle"
    message: str = "ready"
    job: str = ""
    page: str = ""
    fraction: float | None = None
    time: float = field(default_factory=time.time)

    def text(self) -> str:
        """One line: ``sweep: 12 of 48 views (25 %)`` or ``error in load: …``."""
        head = f"{self.job}: " if self.job else ""
        if self.state == "error":
            head = f"error in {self.job}: " if self.job else "error: "
        pct = (
            f" ({self.fraction * 100:.0f} %)"
            if self.state == "running" and self.fraction is not None
            else ""
        )
        return f"{head}{self.message}{pct}"


@dataclass(frozen=True)
class LogLine:
    """One line of the Log: ``time`` (``time.time()``), ``level`` and the ``message``."""

    time: float
    level: str
    message: str

    def text(self) -> str:
        stamp = time.strftime("%H:%M:%S", time.localtime(self.time))
        return f"{stamp} {self.level.upper():<7} {self.message}"


@dataclass(eq=False)
class QuiltItem:
    """One quilt of the session, with its own name and what re-assembles it.

    ``kind`` is ``"sweep"`` (``sweep`` holds the SweepResult) or ``"sht"`` (``views``
    holds the decoded views); ``name`` is the file-name stem Save As proposes; ``path``
    the file it was last saved to (sends use that file's bytes).
    """

    name: str
    kind: str
    quilt: np.ndarray
    layout: QuiltLayout
    fit: str = "letterbox"
    sweep: SweepResult | None = None
    views: list[np.ndarray] | None = None
    path: Path | None = None
    meta: dict[str, object] = field(default_factory=dict)
    fmt: str = "png"
    colour: str = "rgb"

    @property
    def label(self) -> str:
        """The drop-down entry: the name and the kind (the page's info line has the rest)."""
        return f"{self.name} ({self.kind})"

    @property
    def details(self) -> str:
        lay = self.layout
        return f"{self.kind}, {lay.cols} × {lay.rows}, {lay.width} × {lay.height}"


def _part(name: str) -> property:
    """A SessionModel attribute stored in its RecipeState's field ``name`` (setting it
    writes there, whose typed event then fires)."""
    return property(
        lambda self: getattr(self.state, name),
        lambda self, value: setattr(self.state, name, value),
        doc=f"the recipe's {name} (``state.{name}``)",
    )


@dataclass(eq=False)
class SessionModel:
    """The state of one session. Set values through the methods (they emit events)."""

    #: the recipe's parts, one evented dataclass (typed per-field events)
    state: RecipeState = field(default_factory=RecipeState)
    hologram: Hologram | None = None
    check: SweepCheck | None = None
    valid: tuple[bool, str] = (False, "load a hologram first (Input page)")
    result: SweepResult | None = None
    quilts: list[QuiltItem] = field(default_factory=list)
    current: int | None = None
    fit: str = "letterbox"
    calibration: Calibration | None = None
    focus: FocusResult | None = None
    data_dir: Path | None = None
    status: Status = field(default_factory=Status)
    running: dict[str, Status] = field(default_factory=dict)
    errors: list[tuple[str, Exception]] = field(default_factory=list)
    events: SessionEvents = field(default_factory=SessionEvents, repr=False)
    _colour_cache: tuple | None = field(default=None, repr=False)

    # -- the recipe's parts (stored in ``state``) -----------------------------------------
    real_path = _part("real")
    imag_path = _part("imag")
    config_path = _part("config_path")
    preset = _part("preset")
    config = _part("config")
    params = _part("sweep")
    colour = _part("colour")
    device = _part("device")

    def on(self, name: str, callback: Callable) -> Callable:
        """Call ``callback`` on every ``name`` event (see :class:`SessionEvents`)."""
        return getattr(self.events, name).connect(callback)

    def emit(self, name: str, *args) -> None:
        getattr(self.events, name).emit(*args)

    # -- inputs ---------------------------------------------------------------------------
    def set_inputs(self, real=None, imag=None, config=None, variable="", family="") -> None:
        """The files of the hologram loaded: an EXR pair, or one file (``imag`` None) with
        the variable and family chosen for it."""
        st = self.state
        st.real = Path(real) if real else None
        st.imag = Path(imag) if imag else None
        st.config_path = Path(config) if config else None
        st.variable = variable or ""
        st.family = family or ""

    def set_preset(self, preset: Preset | None) -> None:
        self.state.preset = preset
        self.emit("preset", preset)

    def set_hologram(self, hologram: Hologram | None, config: NRSHConfig | None) -> None:
        """A new hologram: the sweep result of the old one is forgotten (its quilts stay,
        each named, in the quilt list)."""
        self.hologram = hologram
        self.state.config = config
        self._colour_cache = None
        if self.result is not None:
            self.result = None
            self.emit("result", None)
        self.emit("hologram", hologram)

    def set_data_dir(self, folder: str | Path | None) -> None:
        self.data_dir = Path(folder).expanduser() if folder else None
        self.emit("data_dir", self.data_dir)

    def set_params(self, params: SweepParams, colour: str | None = None) -> None:
        self.state.sweep = params
        if colour is not None:
            self.state.colour = colour

    def set_check(self, check: SweepCheck | None) -> None:
        self.check = check
        self.emit("check", check)

    def set_validity(self, ok: bool, message: str) -> None:
        self.valid = (ok, message)
        self.emit("validity", ok, message)

    def set_result(self, result: SweepResult | None) -> None:
        self.result = result
        self.emit("result", result)

    def set_calibration(self, calibration: Calibration | None) -> None:
        self.calibration = calibration
        self.emit("calibration", calibration)

    def set_device(self, key: str | None) -> None:
        """The display's model (a catalogue key of :mod:`hol2lfd_qt.lgp.models`; ``""`` or
        None: a real Portrait unit, the Portrait layout rule). The recipe's ``device``:
        its default quilt is the layout and the sweep defaults to its views and cone.
        Emits ``device`` only when the model changes; an unknown model raises
        ParameterError."""
        if key:
            key = get_model(key).key  # a display name ("Go") as its key
        key = key or None
        if key == self.device:
            return
        self.state.device = key
        self.emit("device", key)

    def set_focus(self, result: FocusResult) -> None:
        self.focus = result
        self.emit("focus", result)

    # -- quilts ---------------------------------------------------------------------------
    def unique_name(self, name: str) -> str:
        """``name``, or ``name-2``, ``name-3``… when a quilt item of that kind has it."""
        taken = {q.name for q in self.quilts}
        if name not in taken:
            return name
        i = 2
        while f"{name}-{i}" in taken:
            i += 1
        return f"{name}-{i}"

    def add_quilt(self, item: QuiltItem) -> QuiltItem:
        """Add ``item`` (renamed when its name is taken) and select it."""
        item.name = self.unique_name(item.name)
        self.quilts.append(item)
        self.emit("quilts", self.quilts)
        self.select_quilt(len(self.quilts) - 1)
        return item

    def replace_quilt(self, item: QuiltItem, quilt: np.ndarray, layout: QuiltLayout) -> None:
        """``item`` re-assembled at another size or fit (its file is no longer current)."""
        item.quilt, item.layout, item.path = quilt, layout, None
        self.emit("quilts", self.quilts)
        if self.current_quilt() is item:
            self.emit("quilt", quilt)

    def select_quilt(self, index: int | None) -> None:
        if index is not None and not 0 <= index < len(self.quilts):
            return
        self.current = index
        item = self.current_quilt()
        self.emit("quilt", item.quilt if item is not None else None)

    def current_quilt(self) -> QuiltItem | None:
        if self.current is None or not 0 <= self.current < len(self.quilts):
            return None
        return self.quilts[self.current]

    @property
    def quilt(self) -> np.ndarray | None:
        """The selected quilt (``None`` before any)."""
        item = self.current_quilt()
        return item.quilt if item is not None else None

    @property
    def layout(self) -> QuiltLayout | None:
        item = self.current_quilt()
        return item.layout if item is not None else None

    @property
    def quilt_path(self) -> Path | None:
        item = self.current_quilt()
        return item.path if item is not None else None

    @quilt_path.setter
    def quilt_path(self, path: Path | None) -> None:
        item = self.current_quilt()
        if item is not None:
            item.path = Path(path) if path is not None else None

    @property
    def quilt_source(self) -> str:
        item = self.current_quilt()
        return item.kind if item is not None else ""

    # -- the one status model ------------------------------------------------------------
    def set_status(self, status: Status) -> None:
        """Enter ``status`` (the page banners show it) and keep track of the jobs running."""
        if status.state == "running":
            self.running.pop(status.job, None)
            self.running[status.job] = status  # the latest last
        else:
            self.running.pop(status.job, None)
        self.status = status
        self.emit("status", status)

    def shown_status(self) -> Status:
        """What the status bar shows: an error as it happens; else, while any job runs,
        the latest state of a running job (a quick preview finishing during a sweep does
        not hide the sweep); else the last state."""
        st = self.status
        if st.state == "error" or st.state == "running" or not self.running:
            return st
        return next(reversed(self.running.values()))

    def begin(self, job: str, message: str, *, page: str = "", steps: bool = True) -> None:
        """A job starts: status ``running`` (any earlier error is replaced), logged;
        ``steps=False`` for one without steps to count (no "(0 %)" all along)."""
        self.set_status(Status("running", message, job, page, 0.0 if steps else None))
        self.log(f"{job}: {message}")

    def progress(self, job: str, fraction: float | None, message: str, *, page: str = "") -> None:
        """Progress of the running ``job`` (not logged: the job logs what matters)."""
        frac = None if fraction is None else max(0.0, min(1.0, float(fraction)))
        self.set_status(Status("running", message, job, page, frac))

    def finish(self, job: str, message: str, *, page: str = "", level: str = "info") -> None:
        """``job`` ended well (``done``), or was cancelled (``level="warning"``)."""
        self.set_status(Status("done", message, job, page, 1.0))
        self.log(f"{job}: {message}", level)

    def warn(self, job: str, message: str, *, page: str = "") -> None:
        """``job`` ended with something to heed (a stretched quilt, nothing found): the
        amber ``idle`` state, not the green ``done``, and a warning in the Log."""
        self.set_status(Status("idle", message, job, page))
        self.log(f"{job}: {message}", "warning")

    def stopped(self, job: str, message: str, *, page: str = "") -> None:
        """``job`` was cancelled: back to ``idle``, the message says what was kept."""
        self.set_status(Status("idle", message, job, page))
        self.log(f"{job}: {message}", "warning")

    def report_error(self, where: str, err: Exception, *, page: str = "") -> None:
        """An error: status ``error``, a Log line with its time (and the traceback of
        anything that is not a domain error), the ``error`` event. Never modal."""
        self.errors.append((where, err))
        self.set_status(Status("error", str(err) or type(err).__name__, where, page))
        self.log(f"{where}: {err}", "error")
        if not isinstance(err, Hol2LFDError):
            tb = getattr(err, "__gui_traceback__", None) or "".join(traceback.format_exception(err))
            self.log(tb.rstrip(), "error")
        self.emit("error", where, err)

    def log(self, message: str, level: str = "info") -> None:
        self.emit("log", LogLine(time.time(), level, message))

    # -- derived ------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The name of a sweep of the current inputs (the preset's quilt name)."""
        if self.preset is not None:
            return self.preset.quilt_name
        if self.hologram is not None:
            return self.hologram.name
        return "hologram"

    def colour_inputs(self) -> tuple[Hologram | None, NRSHConfig | None]:
        """The (hologram, config) the computation sees for the chosen colour
        (:func:`hol2lfd_qt.app.pipeline.select_colour`: ``R``/``G``/``B`` keep that one
        channel and its wavelength, shown grey). Cached, so engines keyed by identity
        are reused."""
        holo, cfg = self.hologram, self.config
        if holo is None or cfg is None or self.colour == "rgb":
            return holo, cfg
        cached = self._colour_cache
        if cached is not None and cached[0] is holo and cached[1] is cfg:
            if cached[2] == self.colour:
                return cached[3]

        out = select_colour(holo, cfg, self.colour)
        self._colour_cache = (holo, cfg, self.colour, out)
        return out

    def recipe(self) -> Recipe:
        """The :class:`~hol2lfd_qt.app.recipe.Recipe` of the session
        (:meth:`RecipeState.recipe`: the preset, when one is chosen, with the fields'
        files, config, sweep, colour and display model; else a recipe of the loaded
        hologram). Raises ParameterError when incomplete."""
        return self.state.recipe(self.hologram.name if self.hologram is not None else None)


def quilt_layout(cols: int, rows: int, device: str | None = None) -> QuiltLayout:
    """The quilt layout of ``cols`` × ``rows`` views for a quilt that is not a sweep (the
    SHT views): the recipe's one layout rule (:func:`hol2lfd_qt.app.layout_for`), so the
    SHT quilt follows the display model as the sweep's does. Raises PresetError for an
    unknown model, ParameterError for a bad grid."""
    return layout_for(cols, rows, device)


def elide_words(text: str, fits: Callable[[str], bool], ellipsis: str = " …") -> str:
    """The longest run of whole words of ``text`` that ``fits`` (with ``ellipsis`` when
    shortened): status lines are never cut in the middle of a word."""
    if fits(text):
        return text
    words = text.split()
    lo, hi = 0, len(words)
    while lo < hi:  # binary search on the number of words kept
        mid = (lo + hi + 1) // 2
        if fits(" ".join(words[:mid]) + ellipsis):
            lo = mid
        else:
            hi = mid - 1
    return (" ".join(words[:lo]) + ellipsis).strip() if lo else ellipsis.strip()


# -- display helpers (no numerics beyond picking pixels to show) -------------------------


def format_bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def dataset_card(
    *,
    width: int,
    height: int,
    channels: int,
    pitch_m=None,
    wavelengths_m=None,
    zero_pad: bool = True,
    name: str = "",
    source: str = "",
) -> list[tuple[str, str]]:
    """Rows (label, value) of the dataset card."""
    rows = [("Name", name or "—"), ("Size", f"{width} × {height} px, {channels} channel(s)")]
    if pitch_m is not None:
        px, py = pitch_m
        pitch = f"{px * 1e6:g} µm" if px == py else f"{px * 1e6:g} × {py * 1e6:g} µm"
        rows.append(("Pitch", pitch))
        rows.append(("Physical size", f"{width * px * 1e3:.3f} × {height * py * 1e3:.3f} mm"))
    if wavelengths_m is not None:
        rows.append(("Wavelengths", ", ".join(f"{w * 1e9:g}" for w in wavelengths_m) + " nm"))
    mem = memory_needed((height, width), channels, zero_pad=zero_pad)
    rows.append(
        (
            "Memory",
            f"field {format_bytes(mem['field'])}, loading "
            f"{format_bytes(mem['load_peak'])}, one view ≈ "
            f"{format_bytes(mem['reconstruct'])}, 48-view sweep ≈ "
            f"{format_bytes(mem['sweep'])}",
        )
    )
    if source:
        rows.append(("Files", source))
    return rows


def hologram_thumbnail(hologram, max_size: int = 256) -> tuple[np.ndarray, int]:
    """A grey uint8 picture of the hologram's amplitude, and its ``step``.

    Every ``step``-th sample of the first channel's magnitude (a display, not a
    resampling), scaled to its 99th percentile. The thumbnail covers the whole hologram,
    so aperture footprints given in hologram rows/columns are drawn at ``index / step``.
    """
    h, w = hologram.shape
    step = max(1, int(np.ceil(max(h, w) / max_size)))
    amp = np.abs(hologram.field[::step, ::step, 0])
    if amp.dtype == np.bool_ or amp.dtype.kind in "iu":  # a binary (0/1) or integer field
        amp = amp.astype(np.float32)
    hi = float(np.percentile(amp, 99)) if amp.size else 1.0
    hi = hi if hi > 0 else 1.0
    return np.clip(amp * (255.0 / hi), 0, 255).astype(np.uint8), step


def to_uint8_rgb(image: np.ndarray) -> np.ndarray:
    """A float [0, 1] or uint8/uint16 image (H, W[, C]) as uint8 (H, W, 3) for display."""
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.dtype == np.uint8:
        out = a
    elif a.dtype == np.uint16:
        out = (a >> 8).astype(np.uint8)
    else:
        out = np.clip(np.nan_to_num(a.astype(np.float32)) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    if out.ndim == 2:
        out = np.repeat(out[:, :, None], 3, axis=2)
    return np.ascontiguousarray(out[:, :, :3])
