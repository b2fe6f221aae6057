"""Assemble views into a quilt and split a quilt back into views.

Views are images with row 0 at the top: float arrays in [0, 1], or uint8 / uint16 arrays,
shaped (H, W) or (H, W, C) with C = 1 or 3. All views of one quilt are tone-mapped with
*one* mapping (:class:`ToneMap`), so a 16-bit value gives the same 8-bit value in every tile.
Tiles keep the view's aspect: letterboxed (black bars) or centre-cropped, and resampled with
Pillow's antialiased Lanczos filter in float precision. :func:`assemble` is
:func:`fit_tile` per view then :func:`place_tiles`; the sweep -> quilt path calls the two
steps itself so that each view becomes its tile as soon as it is computed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.quilt.layout import QuiltLayout, tile_origin

FITS = ("letterbox", "crop")


@dataclass(frozen=True)
class ToneMap:
    """Linear map of input values ``[low, high]`` onto ``[0, 1]``, then a gamma.

    ``out = clip((v - low) / (high - low), 0, 1) ** (1 / gamma)``; the quilt stores
    ``round(255 * out)``.
    """

    low: float
    high: float
    gamma: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high)) or self.high <= self.low:
            raise ParameterError(
                f"expected low < high, got low={self.low}, high={self.high}", field="tone"
            )
        if not self.gamma > 0:
            raise ParameterError(f"gamma must be positive, got {self.gamma}", field="tone")

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Map ``values`` to float32 in [0, 1].

        Parameters
        ----------
        values : ndarray
            Any shape, any real dtype.

        Returns
        -------
        ndarray
            float32, the shape of ``values``.
        """
        out = np.asarray(values, dtype=np.float32) - np.float32(self.low)
        out *= np.float32(1.0 / (self.high - self.low))
        np.clip(out, 0.0, 1.0, out=out)
        if self.gamma != 1.0:
            np.power(out, np.float32(1.0 / self.gamma), out=out)
        return out

    @classmethod
    def for_views(cls, views: Sequence[np.ndarray], mode: str | None = None) -> ToneMap:
        """The one mapping used for a set of views.

        ``mode`` ``"full"``: the dtype's full range (float [0, 1], uint8 0–255, uint16
        0–65535). ``"global"``: the minimum and maximum over *all* views together.
        ``None``: ``"global"`` for uint16 views, ``"full"`` otherwise.

        Parameters
        ----------
        views : sequence of ndarray
            The views (all float, all uint8 or all uint16).
        mode : {"full", "global"}, optional
            As above.

        Returns
        -------
        ToneMap

        Raises
        ------
        ParameterError
            Views of different or unsupported dtypes, or an unknown ``mode``.
        """
        kind = _common_kind(views)
        if mode is None:
            mode = "global" if kind == "u16" else "full"
        if mode == "full":
            return {"f": cls(0.0, 1.0), "u8": cls(0.0, 255.0), "u16": cls(0.0, 65535.0)}[kind]
        if mode == "global":
            low = min(float(np.min(v)) for v in views)
            high = max(float(np.max(v)) for v in views)
            if high <= low:  # constant input: map it like the full range would
                return cls.for_views(views, "full")
            return cls(low, high)
        raise ParameterError(f"expected 'full', 'global' or a ToneMap, got {mode!r}", field="tone")


def _kind(view: np.ndarray) -> str:
    if view.dtype == np.uint8:
        return "u8"
    if view.dtype == np.uint16:
        return "u16"
    if np.issubdtype(view.dtype, np.floating):
        return "f"
    raise ParameterError(f"views must be float, uint8 or uint16, got {view.dtype}", field="views")


def _common_kind(views: Sequence[np.ndarray]) -> str:
    kinds = {_kind(np.asarray(v)) for v in views}
    if len(kinds) != 1:
        raise ParameterError(
            f"all views must have the same type, got {sorted(kinds)}", field="views"
        )
    return kinds.pop()


def _as_hwc(view: np.ndarray, index: int) -> np.ndarray:
    view = np.asarray(view)
    if view.ndim == 2:
        view = view[:, :, None]
    if view.ndim != 3 or view.shape[2] not in (1, 3) or min(view.shape[:2]) < 1:
        raise ParameterError(
            f"view {index} has shape {view.shape}; expected (H, W), (H, W, 1) or (H, W, 3)",
            field="views",
        )
    if np.issubdtype(view.dtype, np.floating) and not np.all(np.isfinite(view)):
        raise ParameterError(f"view {index} contains NaN or infinite values", field="views")
    return view


def _resize(channel: np.ndarray, width: int, height: int) -> np.ndarray:
    """Antialiased resize of one float32 channel (Pillow Lanczos, mode 'F')."""
    if channel.shape == (height, width):
        return channel
    from PIL import Image

    img = Image.fromarray(np.ascontiguousarray(channel, dtype=np.float32), mode="F")
    return np.asarray(img.resize((width, height), Image.Resampling.LANCZOS), dtype=np.float32)


def fit_view(
    view: np.ndarray,
    tile_width: int,
    tile_height: int,
    *,
    fit: str = "letterbox",
    pixel_aspect: float = 1.0,
) -> np.ndarray:
    """Fit one float32 (H, W, C) view into a tile, keeping its aspect as shown.

    Parameters
    ----------
    view : numpy.ndarray
        float32 (H, W, C), square pixels.
    tile_width, tile_height : int
        Tile size in quilt pixels.
    fit : {"letterbox", "crop"}
        Scale the whole view into the tile and pad with black, or crop the view's centre
        to the tile's shown aspect and scale it to fill.
    pixel_aspect : float
        Shown width / height of one tile pixel (:attr:`QuiltLayout.pixel_aspect`): the
        view is squeezed so that it keeps its aspect when the player stretches the tile.

    Returns
    -------
    numpy.ndarray
        float32 (tile_height, tile_width, C).
    """
    h, w, c = view.shape
    out = np.zeros((tile_height, tile_width, c), dtype=np.float32)
    shown_width = tile_width * pixel_aspect
    if fit == "letterbox":
        scale = min(shown_width / w, tile_height / h)
        nw = min(tile_width, max(1, round(w * scale / pixel_aspect)))
        nh = min(tile_height, max(1, round(h * scale)))
        x0, y0 = (tile_width - nw) // 2, (tile_height - nh) // 2
        for k in range(c):
            out[y0 : y0 + nh, x0 : x0 + nw, k] = _resize(view[:, :, k], nw, nh)
    elif fit == "crop":
        target = shown_width / tile_height
        if w / h > target:
            cw = min(w, max(1, round(h * target)))
            x0 = (w - cw) // 2
            src = view[:, x0 : x0 + cw]
        else:
            ch = min(h, max(1, round(w / target)))
            y0 = (h - ch) // 2
            src = view[y0 : y0 + ch]
        for k in range(c):
            out[:, :, k] = _resize(src[:, :, k], tile_width, tile_height)
    else:
        raise ParameterError(f"expected one of {FITS}, got {fit!r}", field="fit")
    return out


def fit_tile(
    view: np.ndarray,
    layout: QuiltLayout,
    *,
    fit: str = "letterbox",
    tone: ToneMap | None = None,
    index: int = 0,
) -> np.ndarray:
    """The per-view step of :func:`assemble`: one view -> its float tile.

    Tone map, :func:`fit_view` into the layout's tile, clip to [0, 1] -- the same float32
    operations in the same order as :func:`assemble`, so :func:`place_tiles` of these
    tiles gives the bytes :func:`assemble` gives for the views. A caller can fit each view
    as soon as it exists and drop the full-size image.

    Parameters
    ----------
    view : ndarray
        (H, W) or (H, W, C) with C = 1 or 3, float in [0, 1] or uint8 / uint16.
    layout : QuiltLayout
        Its tile size and pixel aspect.
    fit : {"letterbox", "crop"}
        As in :func:`assemble`.
    tone : ToneMap, optional
        The quilt's one mapping; None: the full range of the view's type (what
        :func:`assemble` uses for float and uint8 views; uint16 views are mapped with
        the range of *all* views there, which needs every view first).
    index : int
        The view's index, named in errors.

    Returns
    -------
    ndarray
        float32 (layout.tile_height, layout.tile_width, C), values in [0, 1].

    Raises
    ------
    ParameterError
        A bad shape or type, NaN or infinite values, an unknown ``fit``.
    """
    if fit not in FITS:
        raise ParameterError(f"expected one of {FITS}, got {fit!r}", field="fit")
    view = _as_hwc(view, index)
    mapping = tone if tone is not None else ToneMap.for_views([view], "full")
    return _fit_tile(view, layout, fit, mapping)


#: Views of at least this many pixels are fitted one colour channel per thread (Pillow's
#: resampling releases the GIL); smaller ones in the calling thread.
PARALLEL_PIXELS = 512 * 512
_POOL = None


def _pool():
    """The threads that fit colour channels (three at most), made on first use."""
    global _POOL
    if _POOL is None:
        import os
        from concurrent.futures import ThreadPoolExecutor

        _POOL = ThreadPoolExecutor(
            max_workers=max(1, min(3, os.cpu_count() or 1)), thread_name_prefix="fit_tile"
        )
    return _POOL


def _fit_tile(view: np.ndarray, layout: QuiltLayout, fit: str, mapping: ToneMap) -> np.ndarray:
    """Tone map, fit, clip one checked (H, W, C) view (no validation).

    A large colour view is done one channel per thread: tone mapping and resampling are
    per channel and per element, so the tile is the same to the bit as in one thread."""
    tw, th = layout.tile_width, layout.tile_height
    h, w, c = view.shape
    aspect = layout.pixel_aspect
    if c == 1 or h * w < PARALLEL_PIXELS:
        tile = fit_view(mapping.apply(view), tw, th, fit=fit, pixel_aspect=aspect)
    else:

        def one(k: int) -> np.ndarray:
            return fit_view(
                mapping.apply(view[:, :, k : k + 1]), tw, th, fit=fit, pixel_aspect=aspect
            )

        tile = np.concatenate(list(_pool().map(one, range(c))), axis=2)
    np.clip(tile, 0.0, 1.0, out=tile)
    return tile


def _fit_tile_serial(
    view: np.ndarray, layout: QuiltLayout, fit: str, mapping: ToneMap
) -> np.ndarray:
    """:func:`_fit_tile` in the calling thread only (the reference its tests and the
    benchmark compare with)."""
    tw, th = layout.tile_width, layout.tile_height
    tile = fit_view(mapping.apply(view), tw, th, fit=fit, pixel_aspect=layout.pixel_aspect)
    np.clip(tile, 0.0, 1.0, out=tile)
    return tile


def _put(quilt: np.ndarray, tile: np.ndarray, index: int, layout: QuiltLayout) -> None:
    """Round a float tile (or take a uint8 one) into tile ``index`` of ``quilt``."""
    if tile.dtype != np.uint8:
        tile = np.rint(tile * np.float32(255.0)).astype(np.uint8)
    x, y = tile_origin(index, layout)
    th, tw = layout.tile_height, layout.tile_width
    quilt[y : y + th, x : x + tw] = tile  # broadcasts a grey tile onto R, G, B


def place_tiles(tiles: Sequence[np.ndarray], layout: QuiltLayout) -> np.ndarray:
    """The placing step of :func:`assemble`: fitted tiles (view 0 first) -> the quilt.

    Parameters
    ----------
    tiles : sequence of ndarray
        ``layout.n_views`` tiles of (tile_height, tile_width[, C]), C = 1 or 3: float32
        in [0, 1] from :func:`fit_tile` (stored as ``rint(255 * v)``) or uint8 (as they
        are). Grey tiles are repeated on R, G, B; a black tile stands for a skipped view.

    Returns
    -------
    numpy.ndarray
        uint8 (layout.height, layout.width, 3); view 0 in the bottom-left tile.

    Raises
    ------
    ParameterError
        Not ``layout.n_views`` tiles, or a tile of another size.
    """
    if len(tiles) != layout.n_views:
        raise ParameterError(
            f"got {len(tiles)} tiles for a {layout.cols}×{layout.rows} "
            f"quilt ({layout.n_views} views)",
            field="views",
        )
    quilt = np.zeros((layout.height, layout.width, 3), dtype=np.uint8)
    want = (layout.tile_height, layout.tile_width)
    for i, tile in enumerate(tiles):
        tile = np.asarray(tile)
        if tile.shape[:2] != want or (tile.ndim == 3 and tile.shape[2] not in (1, 3)):
            raise ParameterError(
                f"tile {i} has shape {tile.shape}; expected {want[0]}×{want[1]}[×C]",
                field="views",
            )
        _put(quilt, tile if tile.ndim == 3 else tile[:, :, None], i, layout)
    return quilt


def assemble(
    views: Sequence[np.ndarray],
    layout: QuiltLayout | None = None,
    *,
    fit: str = "letterbox",
    tone: ToneMap | str | None = None,
) -> np.ndarray:
    """Pack ``views`` (view 0 first) into a quilt image.

    Each view goes through :func:`fit_tile` and the tiles through :func:`place_tiles`'s
    rounding, so a caller that fits views one by one gets the same bytes.

    Parameters
    ----------
    views : sequence of arrays
        ``layout.n_views`` images, (H, W) or (H, W, C) with C = 1 or 3, float in [0, 1]
        or uint8 / uint16; all of the same type. Grey views are repeated on R, G, B.
    layout : QuiltLayout, optional
        Defaults to :meth:`QuiltLayout.portrait`.
    fit : {"letterbox", "crop"}
        Keep the view's aspect with black bars, or crop its centre.
    tone : ToneMap, "full", "global" or None
        One mapping applied to every tile (see :meth:`ToneMap.for_views`).

    Returns
    -------
    numpy.ndarray
        uint8 (layout.height, layout.width, 3); view 0 in the bottom-left tile.

    Raises
    ------
    ParameterError
        A bad view, a count that differs from the layout's, an unknown ``fit`` or ``tone``.

    Examples
    --------
    >>> views = [np.full((6, 8), i / 5) for i in range(6)]
    >>> assemble(views, QuiltLayout(3, 2, 12, 6)).shape
    (6, 12, 3)
    """
    layout = QuiltLayout.portrait() if layout is None else layout
    if fit not in FITS:
        raise ParameterError(f"expected one of {FITS}, got {fit!r}", field="fit")
    views = [_as_hwc(v, i) for i, v in enumerate(views)]
    if len(views) != layout.n_views:
        raise ParameterError(
            f"got {len(views)} views for a {layout.cols}×{layout.rows} "
            f"quilt ({layout.n_views} views)",
            field="views",
        )
    mapping = tone if isinstance(tone, ToneMap) else ToneMap.for_views(views, tone)
    quilt = np.zeros((layout.height, layout.width, 3), dtype=np.uint8)
    for i, view in enumerate(views):
        _put(quilt, _fit_tile(view, layout, fit, mapping), i, layout)
    return quilt


def split(quilt: np.ndarray, layout: QuiltLayout) -> list[np.ndarray]:
    """Cut a quilt back into its tiles, view 0 first (copies, shape (th, tw, C)).

    Parameters
    ----------
    quilt : ndarray
        The quilt, shape (height, width) or (height, width, C), row 0 at the top.
    layout : QuiltLayout
        Its layout.

    Returns
    -------
    list of ndarray
        ``layout.n_views`` tiles of shape (tile_height, tile_width[, C]), the quilt's dtype.

    Raises
    ------
    ParameterError
        The quilt's size differs from the layout's.
    """
    quilt = np.asarray(quilt)
    if quilt.shape[:2] != (layout.height, layout.width):
        raise ParameterError(
            f"quilt is {quilt.shape[1]}×{quilt.shape[0]} but the layout "
            f"says {layout.width}×{layout.height}",
            field="quilt",
        )
    tw, th = layout.tile_width, layout.tile_height
    tiles = []
    for i in range(layout.n_views):
        x, y = tile_origin(i, layout)
        tiles.append(quilt[y : y + th, x : x + tw].copy())
    return tiles
