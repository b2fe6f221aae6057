"""The CTC views rendered as NRSH renders them (docs/ctc.md, "Views").

Every view goes through the reference engine (NRSH-exact): pixel-mode aperture with
NRSH's index rules (Hann window with ``apod``; Fourier holograms cropped), propagation,
amplitude. The clip limits are those of the FIRST view rendered (NRSH's
``use_first_frame_reference``), or limits given by the caller — the original's limits
when a decoded hologram is rendered for comparison. Each image is then normalised by its
own min and max to 16 bits (NRSH's ``real2uint``) and named
``<prefix><cfg name>_<h>_<v>_[<rows>x<cols>]_<z>.png`` in ``<out>/<cfg name>/``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hol2lfd_qt.app.nrsh import apply_clip, clip_levels, nrsh_view, pixel_window, quantise
from hol2lfd_qt.app.views import AngleAperture, PixelAperture, PixelPosition
from hol2lfd_qt.ctc.holograms import CTCHologram, Viewpoint
from hol2lfd_qt.errors import ApertureOutOfBounds, HologramFileError, ParameterError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.naming import nrsh_name
from hol2lfd_qt.io.nrsh_config import NRSHConfig
from hol2lfd_qt.io.png import write_png
from hol2lfd_qt.io.readfile import read_limited
from hol2lfd_qt.io.views import MAX_FILE_BYTES as MAX_VIEWS_BYTES
from hol2lfd_qt.progress import CancelToken, Progress, check, relay

VIEWS_JSON = "ctc_views.json"


@dataclass(frozen=True, eq=False)
class RenderedView:
    """One rendered CTC view: its (resolved) viewpoint, the uint16 image (H, W, C) and
    its NRSH file stem."""

    viewpoint: Viewpoint
    image: np.ndarray
    stem: str


@dataclass(frozen=True, eq=False)
class RenderResult:
    """The views of one hologram, the clip limits used for all of them, and the views
    NRSH would drop (aperture outside the hologram) with the reason."""

    views: list[RenderedView]
    clip: tuple[float, float]
    skipped: list[tuple[Viewpoint, str]] = field(default_factory=list)


def _tagged(vp: Viewpoint):
    """The tagged (position, aperture) of a CTC viewpoint."""
    at = PixelPosition(vp.h_pos, vp.v_pos)
    return at, AngleAperture(0.0) if vp.whole else PixelAperture(*vp.aperture)


def _amplitude(hologram: Hologram, config: NRSHConfig, vp: Viewpoint, n: int, total: int, cancel):
    """The reference engine's amplitude of one view (a generator relaying "fft" events)."""
    at, aperture = _tagged(vp)
    gen = nrsh_view(
        hologram, config, distance_m=vp.distance_m, at=at, aperture=aperture, cancel=cancel
    )
    vimg = yield from relay(
        gen, lambda ev: Progress("fft", n, total, f"{vp.label()}: {ev.message}"), cancel=cancel
    )
    return vimg.image


def view_window(hologram: Hologram, vp: Viewpoint):
    """NRSH's pixel-mode window of ``vp`` (``None`` without aperture)."""
    if vp.whole:
        return None
    at, aperture = _tagged(vp)
    return pixel_window(hologram.shape, at, aperture)


def view_stem(config: NRSHConfig, vp: Viewpoint, prefix: str = "") -> str:
    """NRSH's file stem, e.g. ``dices16k_000_1_0_[2048x2048]_0.00656``."""
    return nrsh_name(
        config.name,
        h_angle_deg=vp.h_pos,
        v_angle_deg=vp.v_pos,
        aperture=tuple(vp.aperture),
        distance_m=vp.distance_m,
        prefix=prefix,
    )


def check_supported(ctc: CTCHologram) -> None:
    """Raise ParameterError when this port cannot render ``ctc`` as NRSH does."""
    why = ctc.unsupported()
    if why:
        raise ParameterError(
            f"{ctc.name} ({ctc.family}) needs {why}, which hol2lfd does not implement",
            field="family",
        )


def render_views(
    hologram: Hologram,
    config: NRSHConfig,
    views: list[Viewpoint],
    *,
    clip: tuple[float, float] | None = None,
    prefix: str = "",
    cancel: CancelToken | None = None,
):
    """Render ``views`` of ``hologram`` as NRSH does (a generator; ``drive`` it).

    Parameters
    ----------
    hologram : Hologram
        complex64 (H, W, C), one channel per ``config.wlen``.
    config : NRSHConfig
        The CTC cfg values (method, zero_pad, apod, perc_clip/perc_value, hist_stretch,
        save_intensity).
    views : list of Viewpoint
        In rendering order (the first one sets the clip limits unless ``clip`` is given);
        ``"full"`` apertures are resolved against the hologram size.
    clip : (float, float), optional
        Absolute (min, max) limits for every view (NRSH's clip_min/clip_max).
    prefix : str
        NRSH's name prefix.

    Yields
    ------
    Progress
        "prepare", "fft" between FFT steps, "view" (payload: RenderedView) per view.

    Returns
    -------
    RenderResult

    Raises
    ------
    ApertureOutOfBounds
        When no view fits in the hologram (views that do not fit are skipped, as NRSH
        drops them with a warning, and listed in the result).
    Cancelled
        When ``cancel`` is set (checked between FFT steps).
    """
    todo, skipped = [], []
    for vp in views:
        vp = vp.resolved(hologram.shape)
        win = view_window(hologram, vp)
        if win is not None and not win.valid:
            skipped.append((vp, win.reason))
        else:
            todo.append(vp)
    if not todo:
        reasons = "; ".join(f"{vp.label()}: {r}" for vp, r in skipped[:3])
        raise ApertureOutOfBounds(
            f"no CTC view fits in the {hologram.shape[0]}x{hologram.shape[1]} hologram ({reasons})",
            views=[(i, r) for i, (_vp, r) in enumerate(skipped)],
        )
    msg = f"{len(todo)} view(s)" + (f", {len(skipped)} outside the hologram" if skipped else "")
    yield Progress("prepare", 0, len(todo), msg)
    out: list[RenderedView] = []
    levels = clip
    for n, vp in enumerate(todo):
        check(cancel)
        amp = yield from _amplitude(hologram, config, vp, n, len(todo), cancel)
        if levels is None:
            levels = clip_levels(amp, config)
        img = quantise(apply_clip(amp, levels, config), 16)
        del amp
        rv = RenderedView(vp, img, view_stem(config, vp, prefix))
        out.append(rv)
        yield Progress("view", n + 1, len(todo), f"{vp.label()} done", payload=rv)
    return RenderResult(out, (float(levels[0]), float(levels[1])), skipped)


def write_views(
    result: RenderResult, config: NRSHConfig, out_dir: str | Path, *, source: str = ""
) -> list[Path]:
    """Write the views as 16-bit PNGs into ``<out_dir>/<cfg name>/`` and a
    ``ctc_views.json`` beside them (clip limits, viewpoints, file names).

    Returns the PNG paths. Existing files of the same names are replaced atomically;
    nothing else in the folder is touched.
    """

    folder = Path(out_dir) / config.name
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for rv in result.views:
        img = rv.image[:, :, 0] if rv.image.shape[2] == 1 else rv.image
        paths.append(write_png(folder / f"{rv.stem}.png", img, fast=True))
    doc = {
        "format": 1,
        "config": config.name,
        "source": source,
        "clip": list(result.clip),
        "views": [
            {
                "file": p.name,
                "distance_m": rv.viewpoint.distance_m,
                "h_pos": rv.viewpoint.h_pos,
                "v_pos": rv.viewpoint.v_pos,
                "aperture": list(rv.viewpoint.aperture),
            }
            for p, rv in zip(paths, result.views, strict=True)
        ],
        "skipped": [{"view": vp.label(), "reason": r} for vp, r in result.skipped],
    }
    write_text(folder / VIEWS_JSON, json.dumps(doc, indent=2) + "\n")
    return paths


def read_clip(path: str | Path) -> tuple[float, float]:
    """The clip limits stored in a ``ctc_views.json`` (or the folder holding one).

    Raises
    ------
    HologramFileError
        Missing file or no valid ``clip`` field (names the file).
    """
    p = Path(path)
    if p.is_dir():
        p = p / VIEWS_JSON
    try:
        doc = json.loads(read_limited(p, limit=MAX_VIEWS_BYTES, what="views.json"))
        lo, hi = (float(x) for x in doc["clip"])
    except FileNotFoundError:
        raise HologramFileError(f"{p}: file not found", p) from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise HologramFileError(f"{p}: field 'clip': expected [min, max] ({err})", p) from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise HologramFileError(f"{p}: field 'clip': expected min <= max, got {[lo, hi]}", p)
    return lo, hi
