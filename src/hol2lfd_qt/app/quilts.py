"""Quilts as user actions: the layout for (cols, rows, device), a quilt from views, the
quilt's file, its native (interleaved) image, a Go export, the codec of a quilt video
(:func:`quilt_video_codec`, Looking Glass's rule), and sending it to a display.

Every route that makes a quilt comes here: ``hol2lfd sweep --quilt`` and ``batch``
through :func:`hol2lfd_qt.app.pipeline.run_recipe`, ``hol2lfd quilt`` and the Quilt page
from a folder of views (:func:`quilt_from_views`), the SHT views
(:func:`hol2lfd_qt.app.sht.sht_quilt`), the Display page (:func:`native_image`). The
layout rule is :func:`layout_for` (``Recipe.layout`` asks it too).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from hol2lfd_qt.app.devices import layout_for
from hol2lfd_qt.app.pipeline import (
    quilt_from_sweep,
    quilt_from_tiles,
    send,
    tile_views,
    view_to_tile,
)
from hol2lfd_qt.quilt import (
    GoExport,
    QuiltLayout,
    assemble,
    export_go,
    load_quilt,
    native_image,
    parse_quilt_filename,
    prepare_lens,
    quilt_filename,
    quilt_layout_of,
    save_quilt,
    split,
    view_angle_deg,
    view_for_angle,
    virtual_lens_view,
)
from hol2lfd_qt.quilt.video_codec import VideoCodec, quilt_video_codec

__all__ = [
    "GoExport",
    "QuiltLayout",
    "VideoCodec",
    "assemble",
    "export_go",
    "layout_for",
    "load_quilt",
    "native_image",
    "parse_quilt_filename",
    "prepare_lens",
    "quilt_filename",
    "quilt_from_sweep",
    "quilt_from_tiles",
    "quilt_from_views",
    "quilt_layout_of",
    "quilt_video_codec",
    "save_quilt",
    "send",
    "split",
    "tile_views",
    "view_angle_deg",
    "view_for_angle",
    "view_to_tile",
    "virtual_lens_view",
]


def quilt_from_views(
    views: Mapping[int, np.ndarray] | Sequence[np.ndarray],
    layout: QuiltLayout,
    *,
    fit: str = "letterbox",
    tone=None,
) -> np.ndarray:
    """The quilt of ``views`` (view i to tile i; a view missing from a mapping is a
    black tile), one tone mapping for every tile.

    Parameters
    ----------
    views : mapping of int to ndarray, or sequence of ndarray
        The views (float in [0, 1], or uint8/uint16 images).
    layout : QuiltLayout
    fit : str
        ``letterbox`` or ``crop``.
    tone : ToneMap or None
        See :func:`hol2lfd_qt.quilt.assemble`.

    Returns
    -------
    ndarray
        uint8 (layout.height, layout.width, 3).
    """
    if isinstance(views, Mapping):
        views = tile_views(dict(views), layout.n_views)
    return assemble(list(views), layout, fit=fit, tone=tone)
