"""The live quilt's rendering: one parameter set -> a coarse quilt, then the full one.

:class:`LiveRenderer` keeps what does not change between two parameter sets: the loaded
hologram (always), its colour selection, and the engine with its prepared state (the
fast engine's kept spectra and orthographic column passes) as long as what the engine's
numbers depend on is the same (:meth:`LiveRenderer.engine`): an orthographic change of
angles or ψ only does per-view work; a perspective one keeps the engine but makes it
forget the sizes it grew to, so that every full quilt is the batch quilt's bytes (the
residual transfer functions and y spectra the new views ask for again are kept).

Which view is in which tile
---------------------------
Tile ``i`` of a live quilt is view ``i`` of the recipe's sweep, seen from
``recipe.sweep.angles_deg()[i] = (θ_i, φ_i)`` (:func:`tile_angles`; one sweep: θ from
``h_range_deg[0]`` to ``h_range_deg[1]`` in ``n - 1`` equal steps, φ along
``v_range_deg`` with it), in the tile order of :func:`hol2lfd_qt.quilt.assemble` (view 0
bottom left, row-major from the bottom). The GUI's Preview slider at θ shows the view at
(θ, φ(θ)) with φ following the same linear φ range, so the slider at θ_i shows tile i's
view, and :func:`tile_for_angle` gives the tile of a slider angle (the nearest θ_i). The full live quilt has the
bytes of ``hol2lfd sweep --quilt-only`` for the same recipe.

The coarse quilt
----------------
Fewer distinct views, each repeated across its neighbouring tiles, at a lower tile
resolution: ``coarse_views`` views (default 6) evenly spaced over the computed ones,
first and last included; every other tile shows the computed view nearest to it (ties
to the lower index). Its quilt is ``coarse_scale`` (default 2) times smaller each way
(:func:`coarse_layout`: same cols × rows and shown aspect, tiles of
``tile_width // 2 × tile_height // 2``; the display stretches it). The full pass then
computes only the views the coarse one did not (the coarse views' images are kept and
fitted again at the full tile size), so the full quilt is the batch quilt's bytes.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from hol2lfd_qt.app.device_quilt import for_display
from hol2lfd_qt.app.loading import select_colour
from hol2lfd_qt.app.pipeline import view_to_tile
from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.optics.engines import get_engine
from hol2lfd_qt.optics.sweep import clipped_view, validate_sweep
from hol2lfd_qt.progress import CancelToken
from hol2lfd_qt.quilt import QuiltLayout
from hol2lfd_qt.quilt.assemble import place_tiles

#: Distinct views of the coarse quilt (each repeated over its neighbours).
COARSE_VIEWS = 6
#: The coarse quilt is this many times smaller each way than the full one.
COARSE_SCALE = 2
#: Threads fitting the tiles while the engine computes the next views.
TILE_THREADS = 2


@dataclass(frozen=True)
class LiveQuilt:
    """One quilt of a live render.

    Parameters
    ----------
    kind : str
        ``"coarse"`` or ``"full"``.
    quilt : ndarray
        uint8 (layout.height, layout.width, 3).
    layout : QuiltLayout
    views : tuple of int
        The distinct views computed for it (tile indices).
    tile_view : tuple of int
        For each tile, the view it shows (-1: a skipped view, black).
    note : str
        What the quilt is, one line (``coarse: 6 of 48 views, each repeated over its
        neighbours``).
    timings : dict
        Seconds spent on this render so far: ``engine_s`` (the views, in this thread),
        ``fit_s`` (the tiles, in the tile thread, overlapping the next views),
        ``place_s`` (waiting for the last tiles and placing them).
    """

    kind: str
    quilt: np.ndarray
    layout: object
    views: tuple[int, ...]
    tile_view: tuple[int, ...]
    note: str
    timings: dict = field(default_factory=dict, compare=False)


def coarse_indices(n: int, count: int = COARSE_VIEWS) -> list[int]:
    """``count`` positions evenly spread over ``range(n)``, first and last included.

    Parameters
    ----------
    n : int
    count : int

    Returns
    -------
    list of int

    >>> coarse_indices(48, 6), coarse_indices(3, 6), coarse_indices(1, 6)
    ([0, 9, 19, 28, 38, 47], [0, 1, 2], [0])
    """
    if n <= count:
        return list(range(n))
    if count <= 1:
        return [0]
    return sorted({round(k * (n - 1) / (count - 1)) for k in range(count)})


def coarse_layout(layout, scale: int = COARSE_SCALE):
    """``layout`` with tiles ``scale`` times smaller each way, the same shown aspect.

    Parameters
    ----------
    layout : QuiltLayout
    scale : int

    Returns
    -------
    QuiltLayout

    >>> from hol2lfd_qt.quilt import QuiltLayout
    >>> c = coarse_layout(QuiltLayout.portrait())
    >>> (c.width, c.height, c.tile_width, c.tile_height, round(c.aspect, 4))
    (1680, 1680, 210, 280, 0.75)
    """

    if scale <= 1:
        return layout
    tw = max(1, layout.tile_width // scale)
    th = max(1, layout.tile_height // scale)
    return QuiltLayout(
        layout.cols, layout.rows, tw * layout.cols, th * layout.rows, quilt_aspect=layout.aspect
    )


def tile_angles(recipe: Recipe) -> list[tuple[float, float]]:
    """(θ_i, φ_i) in degrees of tile i = 0 … N−1 (the module docstring's mapping).

    Parameters
    ----------
    recipe : Recipe

    Returns
    -------
    list of (float, float)
    """
    return recipe.sweep.angles_deg()


def tile_for_angle(recipe: Recipe, theta_deg: float) -> int:
    """The tile whose view the Preview slider at ``theta_deg`` shows: the nearest θ_i
    (ties to the lower tile; a grid's first row).

    Returns
    -------
    int
        0 … N−1.

    Parameters
    ----------
    recipe : Recipe
    theta_deg : float
    """
    angles = tile_angles(recipe)
    return min(range(len(angles)), key=lambda i: (abs(angles[i][0] - theta_deg), i))


def nearest_view(tile: int, computed: list[int]) -> int:
    """The computed view shown in ``tile`` of a coarse quilt: the nearest, ties to the lower.

    Parameters
    ----------
    tile : int
    computed : list of int
        The computed views.

    Returns
    -------
    int

    >>> nearest_view(5, [0, 9, 19]), nearest_view(14, [0, 9, 19]), nearest_view(15, [0, 9, 19])
    (9, 9, 19)
    """
    return min(computed, key=lambda v: (abs(v - tile), v))


def _tile_bytes(fit, image: np.ndarray, spent: list) -> np.ndarray:
    """``fit(image)`` rounded to the uint8 tile :func:`~hol2lfd_qt.quilt.assemble.place_tiles`
    stores (``rint(255 * v)``, the same operation), in the tile thread."""
    t0 = time.perf_counter()
    tile = np.rint(fit(image) * np.float32(255.0)).astype(np.uint8)
    spent[0] += time.perf_counter() - t0
    return tile


class LiveRenderer:
    """Renders recipes of one hologram as live quilts, keeping the prepared engine.

    Parameters
    ----------
    hologram : Hologram
        The loaded hologram (all its channels).
    coarse_views : int
        Distinct views of the coarse quilt; 0: no coarse quilt (the full one only).
    coarse_scale : int
        The coarse quilt is this many times smaller each way (1: full-size tiles).
    exact : bool
        Every full quilt the batch quilt's bytes (a fresh perspective engine per angle
        or ψ change); False: the perspective engine kept too (see :meth:`engine`).
    device_info : DisplayInfo or None
        What the connected display reports: its quilt is the layout rendered for
        (:func:`~hol2lfd_qt.app.device_quilt.for_display`); None: the recipe's layout.
    """

    def __init__(
        self,
        hologram,
        *,
        coarse_views: int = COARSE_VIEWS,
        coarse_scale: int = COARSE_SCALE,
        exact: bool = True,
        device_info=None,
    ):
        self.hologram = hologram
        self.device_info = device_info
        self.exact = bool(exact)
        self.coarse_views = int(coarse_views)
        self.coarse_scale = int(coarse_scale)
        self._engine = None
        self._engine_key = None
        self._views_key = None  # the perspective views the exact engine was last sized for
        self._colour = None
        # two tile threads: a fit (Pillow releases the GIL) costs about an engine view
        self._pool = ThreadPoolExecutor(TILE_THREADS, thread_name_prefix="hol2lfd-live-tile")
        #: engines made so far (a changed distance, colour or engine makes a new one)
        self.engines_made = 0

    def close(self) -> None:
        """Stop the tile thread."""
        self._pool.shutdown(wait=True, cancel_futures=True)

    def selected(self, recipe: Recipe):
        """(hologram, config) of the recipe's colour (kept while the colour and config are).

        Parameters
        ----------
        recipe : Recipe

        Returns
        -------
        (Hologram, NRSHConfig)
        """
        key = (recipe.colour, recipe.config)
        if self._colour is None or self._colour[0] != key:
            self._colour = (key, select_colour(self.hologram, recipe.config, recipe.colour))
        return self._colour[1]

    def engine(self, recipe: Recipe):
        """The engine for ``recipe``: the kept one while the hologram's colour, the config,
        the distance, the engine and the phase precision stay the same; a new one
        otherwise.

        Perspective views need one more step: the fast engine grows its perspective work
        arrays to the widest window it has computed, and a view computed on a larger
        grid differs from the batch sweep's (up to ~1 % in amplitude), so when the views'
        angles or ψ change the kept engine forgets its sizes
        (:meth:`~hol2lfd_qt.optics.engines.fast.FastEngine.forget_history`): the next
        views are a fresh engine's, to the byte, while the arrays whose keys the new
        plan asks for again (T_res, the y spectrum of the same window rows and grid) are
        not computed twice. The orthographic preparation (per ψ and φ, kept by the
        engine) gives the same bytes after any angle or ψ change (tested), so
        orthographic changes of θ/φ range, ψ, cols/rows, fit reuse the engine as it is;
        so do the fit and the layout for both models. With ``exact`` False the
        perspective engine keeps its sizes too (faster; its full quilts are then
        labelled as within the fast engine's tolerance of the batch's).

        Parameters
        ----------
        recipe : Recipe

        Returns
        -------
        Engine
        """

        p = recipe.sweep
        key = (recipe.colour, recipe.config, p.distance_m, p.engine, p.float64_phase, p.view)
        views = None
        if p.view == "perspective" and self.exact:
            views = (p.h_range_deg, p.v_range_deg, p.cols, p.rows, p.grid, p.aperture_deg)
        if self._engine is None or self._engine_key != key:
            holo, config = self.selected(recipe)
            self._engine = None  # free the old engine's arrays first
            self._engine = get_engine(p.engine)(
                holo, config, distance_m=p.distance_m, float64_phase=p.float64_phase
            )
            self._engine_key = key
            self.engines_made += 1
        elif views is not None and views != self._views_key:
            self._engine.forget_history()  # a fresh engine's bytes; its kept arrays stay
        self._views_key = views
        return self._engine

    def render(
        self, recipe: Recipe, cancel: CancelToken | None = None, on_view=None
    ) -> Iterator[LiveQuilt]:
        """Generator: the coarse quilt (unless ``coarse_views`` is 0 or it would be the
        full one), then the full quilt; ``cancel`` is checked between FFT steps.
        ``on_view(done, total)`` is called as the full quilt's views are computed (those
        the coarse quilt computed count as done).

        Parameters
        ----------
        recipe : Recipe
        cancel : CancelToken, optional

        Yields
        ------
        LiveQuilt

        Raises
        ------
        ApertureOutOfBounds
            A view does not fit (and the sweep does not skip it).
        Cancelled
            ``cancel`` was set.
        """

        holo, config = self.selected(recipe)
        recipe, layout, _ = for_display(recipe, self.device_info)
        res = validate_sweep(holo, recipe.sweep)
        todo = [v for v in res.views if v.valid]
        if not todo:
            raise ParameterError(
                "no view to put in the quilt (every view was skipped)", field="views"
            )
        engine = self.engine(recipe)
        fit = view_to_tile(layout, colour=recipe.colour, fit=recipe.quilt.fit)
        tiles: dict[int, object] = {}
        state = {"levels": None, "engine_s": 0.0, "fit_s": [0.0]}
        first = [todo[i] for i in coarse_indices(len(todo), self.coarse_views)]
        if self.coarse_views and len(first) < len(todo):
            small = coarse_layout(layout, self.coarse_scale)
            fit_small = view_to_tile(small, colour=recipe.colour, fit=recipe.quilt.fit)
            images = {}
            for vc in first:
                images[vc.index] = yield from self._view(
                    engine, config, recipe, vc, None, state, cancel
                )
                tiles[vc.index] = self._pool.submit(
                    _tile_bytes, fit_small, images[vc.index], state["fit_s"]
                )
            yield self._quilt("coarse", tiles, small, todo, state)
            if small is not layout:
                tiles = {
                    i: self._pool.submit(_tile_bytes, fit, img, state["fit_s"])
                    for i, img in images.items()
                }
            del images
        for vc in todo:
            if vc.index not in tiles:
                tiles[vc.index] = yield from self._view(
                    engine, config, recipe, vc, fit, state, cancel
                )
                if on_view is not None:
                    on_view(len(tiles), len(todo))
        yield self._quilt("full", tiles, layout, todo, state)

    def _view(self, engine, config, recipe, vc, fit, state, cancel):
        """One view's tile (a future: fitted in the tile thread while the next computes),
        or with ``fit`` None its clipped image; the clip levels are the first computed
        view's, as in the batch sweep."""

        t0 = time.perf_counter()
        _, img, state["levels"] = yield from clipped_view(
            engine, vc, recipe.sweep, config, state["levels"], cancel, lambda ev: None
        )
        state["engine_s"] += time.perf_counter() - t0
        if fit is None:
            return img
        return self._pool.submit(_tile_bytes, fit, img, state["fit_s"])

    def _quilt(self, kind: str, futures: dict, layout, todo, state) -> LiveQuilt:
        """Place the tiles: each computed view in its own tile, the others (coarse) the
        nearest computed view, skipped views black."""

        t0 = time.perf_counter()
        tiles = {i: np.ascontiguousarray(f.result()) for i, f in futures.items()}
        computed = sorted(tiles)
        valid = {vc.index for vc in todo}
        tile_view = tuple(
            -1 if i not in valid else (i if i in tiles else nearest_view(i, computed))
            for i in range(layout.n_views)
        )
        black = np.zeros_like(tiles[computed[0]])
        quilt = place_tiles([tiles[v] if v >= 0 else black for v in tile_view], layout)
        kept = "" if self.exact else " (kept engine: within the fast engine's tolerance)"
        note = (
            f"full: {len(computed)} views{kept}"
            if kind == "full"
            else f"coarse: {len(computed)} of {len(todo)} views, each repeated over its "
            f"neighbours, {layout.tile_width}×{layout.tile_height} tiles"
        )
        timings = {
            "engine_s": state["engine_s"],
            "fit_s": state["fit_s"][0],
            "place_s": time.perf_counter() - t0,
        }
        return LiveQuilt(kind, quilt, layout, tuple(computed), tile_view, note, timings)
