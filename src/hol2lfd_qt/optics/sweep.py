"""The Hol2LFD angle sweep: N_h · N_v views, checked up front, as a progress generator.

``run_sweep`` validates every aperture before any work (NRSH checks all views first),
renders the views with the chosen engine, clips every view with the levels of the first
one (NRSH's default) and returns a :class:`SweepResult`. It yields ``Progress`` events:
"prepare", "fft" between FFT steps (cancel is checked there), and "view" with the
finished :class:`ViewResult` as payload. ``write_sweep`` writes the NRSH-named PNGs and
``views.json`` (docs/nrsh_port.md, "The sweep").
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import ApertureOutOfBounds
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.optics.engines import get_engine
from hol2lfd_qt.optics.kernels import aperture as ap
from hol2lfd_qt.optics.kernels.postprocess import apply_clip, clip_levels
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.optics.sweep_files import (
    SweepFiles,
    view_stems,
    views_document,
    write_sweep,
    write_view,
)
from hol2lfd_qt.optics.sweep_types import (
    SweepCheck,
    SweepResult,
    ViewCheck,
    ViewResult,
    release_pages,
)
from hol2lfd_qt.progress import CancelToken, Progress, check, drive, relay


def check_sweep(hologram: Hologram, params: SweepParams) -> SweepCheck:
    """Check every view of ``params`` against NRSH's out-of-bounds rule (no work done).

    Perspective and ``nrsh-orthographic`` use NRSH's window rule (the latter on the
    spectrum array of the same size); the physical orthographic view needs its direction
    band inside the sampled spectrum for every wavelength.

    Parameters
    ----------
    hologram : Hologram
        Its shape, pitch and wavelengths.
    params : SweepParams
        The sweep.

    Returns
    -------
    SweepCheck
        Per-view validity and the largest angles that fit.
    """
    shape, pitch = hologram.shape, hologram.pitch
    a = params.aperture_deg
    out = [
        view_check(hologram, i, params.distance_m, th, ph, a, params.view)
        for i, (th, ph) in enumerate(params.angles_deg())
    ]
    vs = sorted({v.v_angle_deg for v in out}, key=abs)
    worst_v = vs[-1] if vs else 0.0
    if params.view == "orthographic":
        mx = ap.max_orthographic_angle_deg(
            pitch, hologram.wavelengths, aperture_deg=a, v_angle_deg=worst_v
        )
        mv = ap.max_orthographic_angle_deg(pitch, hologram.wavelengths, aperture_deg=a, axis="v")
    else:
        mx = ap.max_valid_angle_deg(
            shape, pitch, distance_m=params.distance_m, aperture_deg=a, v_angle_deg=worst_v
        )
        mv = ap.max_valid_angle_deg(
            shape, pitch, distance_m=params.distance_m, aperture_deg=a, axis="v"
        )
    return SweepCheck(tuple(out), mx, mv)


def validate_sweep(hologram: Hologram, params: SweepParams) -> SweepCheck:
    """:func:`check_sweep`, raising :class:`ApertureOutOfBounds` when a view does not fit
    (unless ``params.skip_out_of_bounds``) or when no view fits at all.

    Parameters
    ----------
    hologram : Hologram
        Its shape, pitch and wavelengths.
    params : SweepParams
        The sweep.

    Returns
    -------
    SweepCheck
        Per-view validity (invalid views only with ``skip_out_of_bounds``).

    Raises
    ------
    ApertureOutOfBounds
        Naming the views that do not fit and the largest angle that would.
    """
    res = check_sweep(hologram, params)
    bad = res.invalid
    if bad and (not params.skip_out_of_bounds or len(bad) == len(res.views)):
        msg = res.message()
        if params.skip_out_of_bounds:
            msg = "no view fits: " + msg
        else:
            msg += " (or skip them with --skip-out-of-bounds)"
        raise ApertureOutOfBounds(
            msg, views=[(v.index, v.reason) for v in bad], max_angle_deg=res.max_angle_deg
        )
    return res


#: Above this many bytes of view images, a sweep keeps them in unlinked temporary files
#: (memory maps the OS can page out) instead of RAM: a dices4k reference sweep holds
#: 48 × 192 MiB = 9 GiB of float32 images.
SPILL_BYTES = int(os.environ.get("HOL2LFD_SPILL_BYTES", 2 * 1024**3))


def _spill(image: np.ndarray) -> np.ndarray:
    """A copy of ``image`` in an unlinked temporary file (np.memmap, read-only)."""
    import tempfile

    with tempfile.TemporaryFile(prefix="hol2lfd-view-") as fh:
        mm = np.memmap(fh, dtype=image.dtype, mode="w+", shape=image.shape)
        mm[...] = image
        mm.flush()
    release_pages(mm)
    mm.flags.writeable = False
    return mm


def run_sweep(
    hologram: Hologram,
    config: NRSHConfig,
    params: SweepParams,
    *,
    cancel: CancelToken | None = None,
    keep_amplitudes: bool = False,
    spill_bytes: int | None = None,
    out_dir: str | Path | None = None,
    npy: bool = False,
    reduce_image=None,
    png_compression: str = "auto",
    engine_options: dict | None = None,
):
    """Render every view of ``params`` (a generator; ``drive`` it).

    Parameters
    ----------
    hologram, config, params : Hologram, NRSHConfig, SweepParams
        The field, the reconstruction settings, the sweep.
    cancel : CancelToken or None
        Checked between FFT steps.
    keep_amplitudes : bool
        Keep each view's amplitude in the result too (default: only the "view" event's
        payload carries it; the result keeps the clipped images, half the memory).
    spill_bytes : int or None
        Above this many bytes of kept images (default :data:`SPILL_BYTES`, 2 GiB) they
        are kept in unlinked temporary files (np.memmap) instead of RAM.
    out_dir : str or Path or None
        Write the NRSH-named PNGs (``.npy`` too with ``npy``) here while the next views
        compute (a bounded :class:`~hol2lfd_qt.io.writer.ViewWriter`), then views.json
        with each file's sha256; a cancel or an error removes the files it created.
    npy : bool
        With ``out_dir``: also the float images as ``.npy``.
    png_compression : str
        With ``out_dir``: how the PNGs are deflated (``auto``, ``fast``, ``none``,
        ``small``; :data:`hol2lfd_qt.io.png.PNG_COMPRESSION`).
    reduce_image : callable or None
        ``image -> smaller image`` applied to each clipped float32 (H, W, C) image before
        the result keeps it (the quilt path's tile resize); files and events get the
        full image. It runs in a helper thread while the next view computes.
    engine_options : dict or None
        More keywords for the engine (NRSH 13's ``steps`` and ``options``).

    Yields
    ------
    Progress
        "prepare", "fft" between FFT steps, "view" (payload: the ViewResult) per view.

    Returns
    -------
    SweepResult
        Views in tile order, the first view's clip levels (used for all), skipped views.

    Raises
    ------
    ApertureOutOfBounds
        Before any work, when a view does not fit (see :func:`validate_sweep`).
    Cancelled
        When ``cancel`` is set; checked between FFT steps, so no view completes after it.
    """
    todo, skipped = yield from _prepare(hologram, params)
    check(cancel)
    engine = _engine(hologram, config, params, engine_options)
    files = None
    if out_dir is not None:
        files = SweepFiles(out_dir, config, params, todo, npy, png_compression)
    try:
        views, levels = yield from _render_views(
            engine, todo, config, params, cancel, files, keep_amplitudes, spill_bytes, reduce_image
        )
        result = SweepResult(params, views, levels if levels is not None else (0.0, 0.0), skipped)
        if files is not None:
            views_json = files.finish(result, hologram)
            result = replace(result, views_json=views_json, sha256=dict(files.writer.sha256))
    except BaseException:
        if files is not None:
            files.abort()
        raise
    return result


def _engine(hologram, config, params, engine_options):
    """The sweep's engine (``engine_options``: more keywords, e.g. NRSH 13's steps)."""
    return get_engine(params.engine)(
        hologram,
        config,
        distance_m=params.distance_m,
        float64_phase=params.float64_phase,
        **(engine_options or {}),
    )


def _prepare(hologram, params):
    """Validate the sweep, yield the "prepare" event; (views to compute, skipped indices)."""
    res = validate_sweep(hologram, params)
    todo = [v for v in res.views if v.valid]
    skipped = [v.index for v in res.views if not v.valid]
    yield Progress(
        "prepare",
        0,
        len(todo),
        f"{len(todo)} view(s)" + (f", {len(skipped)} skipped" if skipped else ""),
    )
    return todo, skipped


class _Keeper:
    """What the result keeps of each view: the image, or ``reduce_image`` of it run in one
    helper thread while the next view computes (one view in flight: the thread's input
    is the one extra full-size image), spilled to disk above ``spill_bytes``."""

    def __init__(self, n_views, keep_amplitudes, spill_bytes, reduce_image):
        from concurrent.futures import ThreadPoolExecutor

        self.views: list[ViewResult] = []
        self.n_views, self.keep_amplitudes = n_views, keep_amplitudes
        self.limit = SPILL_BYTES if spill_bytes is None else spill_bytes
        self.spill = None
        self.reduce = reduce_image
        self.pool = None
        if reduce_image is not None:
            self.pool = ThreadPoolExecutor(1, thread_name_prefix="hol2lfd-tile")
        self.pending = None

    def add(self, vr: ViewResult) -> None:
        """Keep ``vr`` (its image reduced in the thread; the previous one collected)."""
        vr = replace(vr, amplitude=vr.amplitude if self.keep_amplitudes else None)
        job = self.pool.submit(self.reduce, vr.image) if self.pool is not None else None
        self.collect()
        self.pending = (vr, job)

    def collect(self) -> None:
        """Wait for the view in flight and keep it (errors of ``reduce_image`` raise)."""
        if self.pending is None:
            return
        vr, job = self.pending
        self.pending = None
        kept = vr.image if job is None else np.ascontiguousarray(job.result())
        if self.spill is None:
            self.spill = kept.nbytes * self.n_views > self.limit
        self.views.append(replace(vr, image=_spill(kept) if self.spill else kept))

    def close(self) -> None:
        """Stop the thread (waits for the view in flight, if any)."""
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)


def clipped_view(engine, vc, params, config, levels, cancel, step):
    """Generator: one view of a sweep rendered and clipped, as every route renders it.

    Parameters
    ----------
    engine : Engine
        The sweep's engine.
    vc : ViewCheck
        The view (its angles and checked window).
    params : SweepParams
        Its aperture and view model.
    config : NRSHConfig
        The clip settings.
    levels : (float, float) or None
        The sweep's clip levels; None: this view's (the first computed view sets them).
    cancel : CancelToken or None
        Checked before, between FFT steps and after.
    step : callable
        The engine's FFT-step event -> what to yield for it (None: nothing).

    Returns
    -------
    (ViewImage, float32 ndarray, (float, float))
        The engine's view (its amplitude and pitch), the clipped image, the levels.
    """
    check(cancel)
    gen = engine.iter_view_image(
        h_angle_deg=vc.h_angle_deg,
        v_angle_deg=vc.v_angle_deg,
        aperture_deg=params.aperture_deg,
        view=params.view,
        cancel=cancel,
        window=vc.window,
    )
    vimg = yield from relay(gen, step, cancel=cancel)
    check(cancel)
    if levels is None:
        levels = clip_levels(vimg.image, config)
    return vimg, apply_clip(vimg.image, levels, config), levels


def _render_views(
    engine, todo, config, params, cancel, files, keep_amplitudes, spill_bytes, reduce_image
):
    """Generator behind :func:`run_sweep`: (views, clip levels)."""
    levels = None
    keeper = _Keeper(len(todo), keep_amplitudes, spill_bytes, reduce_image)
    try:
        for n, vc in enumerate(todo):
            vimg, img, levels = yield from clipped_view(
                engine,
                vc,
                params,
                config,
                levels,
                cancel,
                lambda ev, n=n, vc=vc: Progress(
                    "fft", n, len(todo), f"view {vc.index}: {ev.message}"
                ),
            )
            amp = vimg.image
            vr = ViewResult(
                vc.index, vc.h_angle_deg, vc.v_angle_deg, amp, img, vc.window, vimg.pitch_m
            )
            if files is not None:
                files.submit(n, img)
            keeper.add(vr)
            del amp, img, vimg
            yield Progress("view", n + 1, len(todo), f"view {vc.index} done", payload=vr)
            del vr
        keeper.collect()
    finally:
        keeper.close()
    return keeper.views, levels


def view_check(hologram, index, distance_m, h_angle_deg, v_angle_deg, aperture_deg, view):
    """Whether one view fits, and its window: the one place a view's window is computed
    and checked (the sweep's check, :func:`render_view`, and through them the engines,
    which are handed the window).

    Perspective and ``nrsh-orthographic`` use NRSH's window rule (the latter on the
    spectrum array of the same size); the physical orthographic view needs its direction
    band inside the sampled spectrum for every wavelength (no window).

    Returns
    -------
    ViewCheck

    Parameters
    ----------
    hologram : Hologram
        Its shape, pitch and wavelengths.
    index : int
        The view's tile index.
    distance_m : float
        Reconstruction distance z, metres.
    h_angle_deg, v_angle_deg : float
        θ, φ in degrees (pixel mode: the position h, v in [−1, 1]).
    aperture_deg : float or (int, int)
        ψ in degrees, or NRSH's pixel window.
    view : str
        The view model.
    """
    if view == "orthographic":
        a = float(aperture_deg)
        reason = (
            ap.orthographic_reason(
                hologram.pitch,
                hologram.wavelengths,
                h_angle_deg=h_angle_deg,
                v_angle_deg=v_angle_deg,
                aperture_deg=a,
            )
            if a > 0
            else ""
        )
        return ViewCheck(index, h_angle_deg, v_angle_deg, not reason, reason)
    win = ap.aperture_window(
        hologram.shape,
        hologram.pitch,
        distance_m=distance_m,
        h_angle_deg=h_angle_deg,
        v_angle_deg=v_angle_deg,
        aperture_deg=aperture_deg,
    )
    if win is None:
        return ViewCheck(index, h_angle_deg, v_angle_deg, True)
    return ViewCheck(index, h_angle_deg, v_angle_deg, win.valid, win.reason, win)


def _one_view_window(hologram, distance_m, h_angle_deg, v_angle_deg, aperture_deg, view):
    """The checked window of one view (:func:`view_check`); ApertureOutOfBounds, naming
    the largest angle that fits, when it does not fit."""
    vc = view_check(hologram, 0, distance_m, h_angle_deg, v_angle_deg, aperture_deg, view)
    if vc.valid:
        return vc.window
    if view == "orthographic":
        mx = ap.max_orthographic_angle_deg(
            hologram.pitch,
            hologram.wavelengths,
            aperture_deg=float(aperture_deg),
            v_angle_deg=v_angle_deg,
        )
        raise ApertureOutOfBounds(
            f"orthographic view at h={h_angle_deg:g}°: {vc.reason}; "
            f"largest horizontal angle that fits: ±{mx}°",
            views=[(0, vc.reason)],
            max_angle_deg=mx,
        )
    mx = None
    if not ap.is_pixel_aperture(aperture_deg):
        mx = ap.max_valid_angle_deg(
            hologram.shape,
            hologram.pitch,
            distance_m=distance_m,
            aperture_deg=aperture_deg,
            v_angle_deg=v_angle_deg,
        )
    hint = (
        f"; largest horizontal angle that fits: ±{mx:g}°"
        if mx is not None
        else "; no angle fits at this distance and aperture"
    )
    raise ApertureOutOfBounds(
        f"view at h={h_angle_deg:g}°, v={v_angle_deg:g}° does not fit in the "
        f"hologram: {vc.reason}{hint}",
        views=[(0, vc.reason)],
        max_angle_deg=mx,
    )


def render_view(
    hologram: Hologram,
    config: NRSHConfig,
    *,
    distance_m: float,
    h_angle_deg: float = 0.0,
    v_angle_deg: float = 0.0,
    aperture_deg=0.0,
    view: str = "perspective",
    engine: str = "reference",
    clip: tuple[float, float] | None = None,
    cancel: CancelToken | None = None,
    float64_phase: bool = False,
    on_progress=None,
) -> ViewResult:
    """Render one view; ``clip`` reuses given levels, else this view's own (NRSH).

    Parameters
    ----------
    hologram : Hologram
        The field.
    config : NRSHConfig
        Method, padding, apodisation, clipping.
    distance_m : float
        Reconstruction distance, metres.
    h_angle_deg, v_angle_deg : float
        View angles, degrees.
    aperture_deg : float or (int, int)
        Aperture angle (degrees) or NRSH pixel size; 0: the whole hologram.
    view : str
        ``perspective``, ``orthographic`` or ``nrsh-orthographic``.
    engine : str
        ``reference`` or ``fast``.
    clip : (float, float) or None
        Clip levels to reuse.
    cancel : CancelToken or None
        Checked between FFT steps.
    float64_phase : bool
        Build the transfer function's phase in float64.
    on_progress : callable or None
        Receives the engine's "fft" events.

    Returns
    -------
    ViewResult
        Amplitude, clipped image, window and output pitch.

    Raises
    ------
    ApertureOutOfBounds
        Before any work, when the aperture does not fit, naming the largest angle that
        would.
    """
    win = _one_view_window(hologram, distance_m, h_angle_deg, v_angle_deg, aperture_deg, view)
    eng = get_engine(engine)(hologram, config, distance_m=distance_m, float64_phase=float64_phase)
    vimg = drive(
        eng.iter_view_image(
            h_angle_deg=h_angle_deg,
            v_angle_deg=v_angle_deg,
            aperture_deg=aperture_deg,
            view=view,
            cancel=cancel,
            window=win,
        ),
        on_progress,
    )
    amp = vimg.image
    levels = clip if clip is not None else clip_levels(amp, config)
    return ViewResult(
        0,
        float(h_angle_deg),
        float(v_angle_deg),
        amp,
        apply_clip(amp, levels, config),
        win,
        vimg.pitch_m,
    )


def nrsh_run_order(distances_m, h_angles_deg, v_angles_deg, apertures) -> list[tuple]:
    """NRSH's order of reconstructions for lists of parameters: every combination, the
    distance varying fastest, then h, then v, then the aperture.

    >>> nrsh_run_order([1, 2], [10, 20], [0], [6])
    [(1, 10, 0, 6), (2, 10, 0, 6), (1, 20, 0, 6), (2, 20, 0, 6)]

    Parameters
    ----------
    distances_m, h_angles_deg, v_angles_deg, apertures : sequence
        The parameter lists of an NRSH run.

    Returns
    -------
    list of (z, h, v, aperture)
        Every combination in NRSH's order.
    """
    return [
        (z, h, v, a)
        for a in apertures
        for v in v_angles_deg
        for h in h_angles_deg
        for z in distances_m
    ]


__all__ = [
    "SweepCheck",
    "SweepFiles",
    "SweepResult",
    "ViewCheck",
    "ViewResult",
    "check_sweep",
    "nrsh_run_order",
    "render_view",
    "run_sweep",
    "validate_sweep",
    "view_check",
    "view_stems",
    "views_document",
    "write_sweep",
    "write_view",
]
