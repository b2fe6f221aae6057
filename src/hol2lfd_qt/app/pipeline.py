"""Run a recipe stage by stage: load -> views -> quilt -> optional send.

:func:`run_recipe` is a generator of :class:`~hol2lfd_qt.progress.Progress` events that
returns a :class:`RecipeResult`; the CLI (``sweep``, ``demo``), the GUI's Run and Quilt
pages and ``batch`` all run recipes through it, so the sweep -> quilt step
(:func:`quilt_from_sweep`) and the layout rule (:meth:`Recipe.layout`) exist once. A run
that makes a quilt and does not keep the views (``keep_views``, the GUI's) splits that
step: each view is fitted into its tile as it is computed (:func:`view_to_tile`, in the
sweep's helper thread) and the tiles are placed at the end (:func:`quilt_from_tiles`),
same bytes, no full-size view kept. How views become a quilt (tone mapping, tile order, skipped views) is in docs/user_guide.md.

Stages and their events (``stage``, ``done``/``total``):

* ``"load"``: 0/1 then 1/1 once the hologram is read (skipped when it is given);
* ``"views"``: between FFT steps and when a view finishes; ``done`` counts finished views
  of the ``total`` to compute; a finished view's event carries its
  :class:`~hol2lfd_qt.optics.sweep.ViewResult` in ``payload`` (None otherwise);
* ``"quilt"``: 0/1 then 1/1 around the assembly (placing the tiles, when they were made
  during the views);
* ``"write"``: files being written (``payload`` the path when one is done);
* ``"send"``: 0/1 then 1/1 around showing the quilt on ``display``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hol2lfd_qt.app.device_quilt import display_info, for_display
from hol2lfd_qt.app.loading import (  # noqa: F401 (the loading API, re-exported here)
    CHANNELS,
    load_hologram,
    load_pair,
    read_hologram,
    select_colour,
)
from hol2lfd_qt.app.nrsh13 import sweep_plan
from hol2lfd_qt.app.outputs import staged_folder
from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics import sweep as optics_sweep
from hol2lfd_qt.progress import CancelToken, Progress, check, relay
from hol2lfd_qt.quilt import assemble, quilt_filename, save_quilt
from hol2lfd_qt.quilt.assemble import FITS, fit_tile, place_tiles

if TYPE_CHECKING:
    from hol2lfd_qt.hologram import Hologram
    from hol2lfd_qt.optics.sweep import SweepResult
    from hol2lfd_qt.quilt import QuiltLayout

#: Sub-folder of ``out_dir`` that receives the views and views.json by default.
VIEWS_DIR = "views"


@dataclass
class RecipeResult:
    """What :func:`run_recipe` returns.

    Parameters
    ----------
    recipe : Recipe
        The recipe that was run.
    hologram : Hologram
        The hologram the views were computed from (one channel for a single colour).
    sweep : SweepResult
        The views in quilt-tile order, their clip levels, the skipped view indices. With
        ``tiles`` its images are the quilt's float tiles, not the full-size views; a run
        that only wrote the views (no quilt, not ``keep_views``) keeps empty images.
    quilt : ndarray or None
        uint8 (layout.height, layout.width, 3); None when no quilt was asked for.
    layout : QuiltLayout
        The recipe's layout (:meth:`Recipe.layout`).
    files : dict of str to Path
        What was written: ``"quilt"`` (the quilt PNG/JPEG), ``"views"`` (views.json).
    timings : dict of str to float
        Seconds spent: ``load_s``, ``sweep_s``, ``write_s``, ``total_s``.
    tiles : bool
        ``sweep`` keeps each view as its float32 (tile_height, tile_width, C) tile
        (:func:`view_to_tile`), made as the view was computed (``run_recipe`` with a
        quilt and not ``keep_views``).
    """

    recipe: Recipe
    hologram: Hologram
    sweep: SweepResult
    quilt: np.ndarray | None
    layout: QuiltLayout
    files: dict[str, Path] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    tiles: bool = False


def tile_views(images: dict[int, np.ndarray], n_views: int) -> list[np.ndarray]:
    """Views in quilt-tile order; a missing (skipped) view becomes a black tile.

    Parameters
    ----------
    images : dict of int to ndarray
        View index -> image, all of one shape and dtype.
    n_views : int
        Tiles of the quilt.

    Returns
    -------
    list of ndarray
        ``n_views`` images; the skipped ones are zeros of the first view's shape and dtype,
        so every other view keeps its tile.

    Raises
    ------
    ParameterError
        No view at all, or an index outside ``0..n_views-1``.
    """
    if not images:
        raise ParameterError("no view to put in the quilt (every view was skipped)", field="views")
    bad = [i for i in images if not 0 <= i < n_views]
    if bad:
        raise ParameterError(
            f"view index {bad[0]} outside the quilt's 0..{n_views - 1}", field="views"
        )
    first = images[min(images)]
    black = np.zeros(first.shape, first.dtype)
    return [images.get(i, black) for i in range(n_views)]


def _check_layout(sweep_result: SweepResult, layout: QuiltLayout) -> int:
    n = sweep_result.params.n_views
    if layout.n_views != n:
        raise ParameterError(
            f"a {layout.cols}x{layout.rows} quilt for a sweep of {n} views", field="layout"
        )
    return n


def _colour_of(image: np.ndarray, c: int | None) -> np.ndarray:
    """Channel ``c`` of a 3-channel image (as (H, W)); the image itself otherwise."""
    if c is not None and image.ndim == 3 and image.shape[2] == 3:
        return image[:, :, c]
    return image


def quilt_from_sweep(
    sweep_result: SweepResult, layout: QuiltLayout, *, colour: str = "rgb", fit: str = "letterbox"
) -> np.ndarray:
    """The one sweep -> quilt step: view i to tile i, one tone mapping for all tiles.

    Parameters
    ----------
    sweep_result : SweepResult
        Float views in [0, 1], (H, W, C).
    layout : QuiltLayout
        Must have as many tiles as the sweep has views.
    colour : str
        ``rgb``, or ``R``/``G``/``B``: that channel of 3-channel views, shown grey (views
        computed from one channel are used as they are).
    fit : str
        ``letterbox`` or ``crop``.

    Returns
    -------
    ndarray
        uint8 (layout.height, layout.width, 3). Skipped views are black tiles. The same
        bytes as :func:`quilt_from_tiles` of a sweep kept through :func:`view_to_tile`.

    Raises
    ------
    ParameterError
        The layout does not match the sweep, or no view was computed.
    """

    n = _check_layout(sweep_result, layout)
    c = CHANNELS.get(colour)
    images = {v.index: _colour_of(v.image, c) for v in sweep_result.views}
    return assemble(tile_views(images, n), layout, fit=fit)


def view_to_tile(layout: QuiltLayout, *, colour: str = "rgb", fit: str = "letterbox"):
    """The per-view half of :func:`quilt_from_sweep`: a function image -> its tile.

    Colour selection, then :func:`hol2lfd_qt.quilt.assemble.fit_tile` with the full-range
    mapping that :func:`quilt_from_sweep` uses for float views; given to
    :func:`~hol2lfd_qt.optics.sweep.run_sweep` as ``reduce_image`` so each view becomes
    its tile as soon as it is computed.

    Parameters
    ----------
    layout : QuiltLayout
        The quilt's layout (tile size, pixel aspect).
    colour : str
        ``rgb``, or ``R``/``G``/``B`` (as :func:`quilt_from_sweep`).
    fit : str
        ``letterbox`` or ``crop``.

    Returns
    -------
    callable
        float (H, W, C) view -> float32 (tile_height, tile_width, C') tile in [0, 1].

    Raises
    ------
    ParameterError
        An unknown ``fit`` (at once, not at the first view).
    """

    if fit not in FITS:
        raise ParameterError(f"expected one of {FITS}, got {fit!r}", field="fit")
    c = CHANNELS.get(colour)

    def tile(image: np.ndarray) -> np.ndarray:
        return fit_tile(_colour_of(image, c), layout, fit=fit)

    return tile


def quilt_from_tiles(sweep_result: SweepResult, layout: QuiltLayout) -> np.ndarray:
    """The placing half of :func:`quilt_from_sweep`, for a sweep kept as tiles.

    Parameters
    ----------
    sweep_result : SweepResult
        Its images the tiles made by :func:`view_to_tile` with ``layout``.
    layout : QuiltLayout
        Must have as many tiles as the sweep has views.

    Returns
    -------
    ndarray
        uint8 (layout.height, layout.width, 3). Skipped views are black tiles.

    Raises
    ------
    ParameterError
        The layout does not match the sweep or its tiles, or no view was computed.
    """

    n = _check_layout(sweep_result, layout)
    tiles = tile_views({v.index: v.image for v in sweep_result.views}, n)
    return place_tiles(tiles, layout)


def quilt_metadata(recipe: Recipe, hologram: Hologram, sweep_result: SweepResult) -> dict:
    """The JSON metadata stored with a recipe's quilt (no paths, no timestamps).

    Parameters
    ----------
    recipe : Recipe
    hologram : Hologram
    sweep_result : SweepResult

    Returns
    -------
    dict
        name, hologram, input file names, config name, sweep, clip levels, skipped views,
        colour.
    """
    real, imag = recipe.real, recipe.imag
    return {
        "name": recipe.name,
        "hologram": hologram.name,
        "files": [Path(real).name, Path(imag).name] if real and imag else [],
        "config": recipe.config.name,
        "sweep": recipe.sweep.to_dict(),
        "clip": [float(c) for c in sweep_result.clip],
        "skipped_views": list(sweep_result.skipped),
        "colour": recipe.colour,
    }


def _sweep_stage(
    holo, config, recipe: Recipe, cancel, views_dir=None, reduce_image=None, nrsh=None
):
    """Forward the optics sweep's events as "views" events; returns the SweepResult.

    With ``views_dir`` the view files are written there by the sweep's writer pool while
    the next views compute (removed again if the sweep fails or is cancelled); with
    ``reduce_image`` the result keeps what it makes of each view (the quilt's tiles);
    ``nrsh`` (a :class:`~hol2lfd_qt.app.nrsh13.SweepPlan`) gives the hologram, config,
    sweep and engine keywords of NRSH 13's steps."""

    params, engine_options = recipe.sweep, None
    if nrsh is not None:
        holo, config, params, engine_options = (
            nrsh.hologram,
            nrsh.config,
            nrsh.sweep,
            nrsh.engine_options,
        )
    gen = optics_sweep.run_sweep(
        holo,
        config,
        params,
        engine_options=engine_options,
        cancel=cancel,
        out_dir=views_dir,
        npy=recipe.output.npy,
        reduce_image=reduce_image,
        png_compression=recipe.output.png_compression,
    )
    result = yield from relay(gen, _as_views_event)
    check(cancel)
    return result


def _as_views_event(ev: Progress) -> Progress:
    """A sweep event as the recipe's "views" event (a finished view keeps its payload)."""
    payload = ev.payload if ev.stage == "view" else None
    return Progress("views", ev.done, ev.total, ev.message, payload=payload)


def _views_folder(out_dir, views_dir) -> Path | None:
    """Where a run's view files go: ``views_dir``, else ``<out_dir>/views``; None
    without an output folder."""
    if out_dir is None:
        return None
    return Path(views_dir) if views_dir is not None else Path(out_dir) / VIEWS_DIR


def _load_stage(recipe: Recipe, hologram, data_dir, engine=None, cancel=None):
    """(hologram, config, NRSH 13 sweep plan) of the recipe's colour: the given hologram,
    else the recipe's files read (with "load" events; one more names the engine that runs
    NRSH 13's steps and why, :func:`~hol2lfd_qt.app.nrsh13.sweep_plan`); ``cancel`` is
    checked before and after."""
    check(cancel)
    if hologram is None:
        yield Progress("load", 0, 1, f"reading {recipe.hologram_name}")
        hologram = load_hologram(recipe, data_dir)
        yield Progress("load", 1, 1, f"{hologram.name} loaded")
    holo, config = select_colour(hologram, recipe.config, recipe.colour)
    nrsh = sweep_plan(
        holo, config, recipe.sweep, recipe.nrsh, family=recipe.family_tag, engine=engine
    )
    if nrsh.note is not None:
        yield Progress("load", 1, 1, nrsh.note)
    check(cancel)
    return holo, config, nrsh


def _write_stage(recipe, holo, sweep, quilt, layout, out_dir, vdir):
    """Write the quilt (when given) and name the views.json; nothing without ``out_dir``."""

    files: dict[str, Path] = {}
    if out_dir is None:
        return files
    if quilt is not None:
        path = Path(out_dir) / quilt_filename(recipe.quilt_name, layout, recipe.quilt.format)
        files["quilt"] = save_quilt(path, quilt, layout, quilt_metadata(recipe, holo, sweep))
        yield Progress("write", 1, 2, f"wrote {path.name}", payload=files["quilt"])
    if vdir is not None:  # written by the sweep's writer while it ran (full images)
        files["views"] = sweep.views_json
        yield Progress("write", 2, 2, f"wrote {vdir.name}/", payload=files["views"])
    return files


def _quilt_stage(recipe: Recipe, sweep, layout, cancel, tiles: bool):
    yield Progress("quilt", 0, 1, f"assembling {layout.cols}x{layout.rows} quilt")
    if tiles:
        quilt = quilt_from_tiles(sweep, layout)
    else:
        quilt = quilt_from_sweep(sweep, layout, colour=recipe.colour, fit=recipe.quilt.fit)
    yield Progress("quilt", 1, 1, "quilt assembled")
    check(cancel)
    return quilt


def send(display, quilt: np.ndarray, layout: QuiltLayout, *, cancel: CancelToken | None = None):
    """Show ``quilt`` on ``display`` (a Looking Glass display of ``hol2lfd_qt.lgp``), as a
    generator of "send" events (``drive`` it).

    Parameters
    ----------
    display : Display
        A Looking Glass display (``hol2lfd_qt.lgp``).
    quilt : ndarray
        uint8 (H, W, 3).
    layout : QuiltLayout
        Its layout.
    cancel : CancelToken, optional
        Checked first.

    Yields
    ------
    Progress
        "send" 0/1 then 1/1.
    """
    check(cancel)
    yield Progress("send", 0, 1, "sending the quilt")
    display.show(quilt, layout)
    yield Progress("send", 1, 1, "quilt shown")


def _no_image(image: np.ndarray) -> np.ndarray:
    """What a run that only writes the views keeps of each: an empty (0, 0, C) array."""
    return np.empty((0, 0, image.shape[2] if image.ndim == 3 else 1), np.float32)


def _reducer(recipe: Recipe, layout, tiles: bool, keep: bool):
    """``run_sweep``'s ``reduce_image`` for a run: the tile fit for a quilt, nothing kept
    for a run that only writes the views (their files have the full images), else None."""
    if tiles:
        return view_to_tile(layout, colour=recipe.colour, fit=recipe.quilt.fit)
    return None if keep else _no_image


def run_recipe(
    recipe: Recipe,
    *,
    hologram: Hologram | None = None,
    out_dir: str | Path | None = None,
    write_views: bool = False,
    write_quilt: bool = True,
    views_dir: str | Path | None = None,
    display=None,
    cancel: CancelToken | None = None,
    data_dir: str | Path | None = None,
    keep_views: bool = False,
    engine: str | None = None,
):
    """Run ``recipe``: load -> views -> quilt -> optional send (a generator; ``drive`` it).

    Parameters
    ----------
    recipe : Recipe
    hologram : Hologram, optional
        Already loaded (all its channels); default: read the recipe's files.
    out_dir : path, optional
        Folder of the quilt ``<quilt_name>_qs<cols>x<rows>a<aspect>.<format>``; None: no files.
    write_views : bool
        Also write the NRSH-named views and views.json (to ``views_dir``).
    write_quilt : bool
        Assemble the quilt (and write it when ``out_dir`` is given).
    views_dir : path, optional
        Folder of the views (default ``<out_dir>/views``).
    display : Display, optional
        A Looking Glass display (``hol2lfd_qt.lgp``), shown the quilt it reports.
    cancel : CancelToken, optional
        Checked between stages and between FFT steps.
    data_dir : path, optional
        Folder of the dataset's files.
    keep_views : bool
        Keep the full-size views in ``result.sweep`` (the GUI shows and saves them); else
        a quilt run keeps each view's tile (``result.tiles``) and a run that only writes
        the views keeps empty (0, 0, C) images (the files hold them).
    engine : str, optional
        As asked (None: auto, NRSH 13's reference-only steps run there; fast: refused).

    Yields
    ------
    Progress
        Stages ``load``, ``views``, ``quilt``, ``write``, ``send`` (module docstring).

    Returns
    -------
    RecipeResult

    Raises
    ------
    HologramFileError, ApertureOutOfBounds, ParameterError
        Bad input files, views that do not fit, an impossible quilt.
    Cancelled
        ``cancel`` was set; nothing more is computed or written.
    DeviceError
        The display refused the quilt.
    """
    t0 = time.perf_counter()
    recipe, layout, _ = for_display(recipe, display_info(display))  # a display's own quilt
    holo, config, nrsh = yield from _load_stage(recipe, hologram, data_dir, engine, cancel)
    t1 = time.perf_counter()
    vdir = _views_folder(out_dir, views_dir) if write_views else None
    make_quilt = write_quilt or display is not None
    tiles = make_quilt and not keep_views  # each view becomes its tile as it is computed
    reduce = _reducer(recipe, layout, tiles, keep_views or vdir is None)
    sweep = yield from _sweep_stage(holo, config, recipe, cancel, vdir, reduce, nrsh)
    t2 = time.perf_counter()
    quilt = (yield from _quilt_stage(recipe, sweep, layout, cancel, tiles)) if make_quilt else None
    files = yield from _write_stage(
        recipe, holo, sweep, quilt if write_quilt else None, layout, out_dir, vdir
    )
    t3 = time.perf_counter()
    if display is not None:
        yield from send(display, quilt, layout, cancel=cancel)
    timings = {"load_s": t1 - t0, "sweep_s": t2 - t1, "write_s": t3 - t2}
    timings["total_s"] = time.perf_counter() - t0
    return RecipeResult(recipe, holo, sweep, quilt, layout, files, timings, tiles)


def run_recipe_staged(
    recipe: Recipe,
    out_dir: str | Path,
    *,
    overwrite: bool = False,
    views_subdir: str | None = None,
    **kwargs,
):
    """:func:`run_recipe` into a staging folder that replaces ``out_dir`` at the end.

    The output folder is the user's (:mod:`hol2lfd_qt.app.outputs`): an interrupted,
    cancelled or failed run leaves it as it was; files in it that the program did not
    make are kept, and refused without ``overwrite``; files of the program's earlier run
    that this run does not make again are removed (no folder mixes two runs).

    Parameters
    ----------
    recipe : Recipe
    out_dir : path
        The output folder (quilt and, with ``write_views``, the views).
    overwrite : bool
        Write into a folder holding files the program did not make.
    views_subdir : str, optional
        Sub-folder of ``out_dir`` for the views; None: ``out_dir`` itself.
    **kwargs
        Passed to :func:`run_recipe` (``write_views``, ``write_quilt``, ``hologram``,
        ``cancel``, ``data_dir``, ``display``, ``keep_views``).

    Yields
    ------
    Progress
        As :func:`run_recipe`.

    Returns
    -------
    RecipeResult
        With ``files`` naming the installed paths under ``out_dir``.

    Raises
    ------
    OutputExistsError
        Before anything is computed, when ``out_dir`` holds foreign files and not
        ``overwrite``.
    Cancelled
        ``cancel`` was set (``out_dir`` untouched).
    """

    final = Path(out_dir).resolve()
    known: dict[Path, str] = {}  # the files' digests, hashed as they were written
    with staged_folder(final, overwrite=overwrite, known=known) as staging:
        views = staging / views_subdir if views_subdir else staging
        result = yield from run_recipe(recipe, out_dir=staging, views_dir=views, **kwargs)
        if result.sweep is not None:
            known.update(result.sweep.sha256)
    result.files = {k: final / Path(v).relative_to(staging) for k, v in result.files.items()}
    return result
