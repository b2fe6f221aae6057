"""Quilts: assemble views into the Looking Glass quilt, split, name, save, interleave.

Public API::

    QuiltLayout(cols=8, rows=6, width=3360, height=3360)  # .portrait(), .thesis()
    assemble(views, layout, fit="letterbox"|"crop", tone=None) -> uint8 (H, W, 3)
    split(quilt, layout) -> list of tiles, view 0 first
    tile_origin(index, layout) -> (x, y) of the tile's top-left (row 0 = top)
    quilt_filename(name, layout, ext="png"), parse_quilt_filename(name)
    save_quilt(path, quilt, layout, metadata) -> Path; load_quilt(path)
    export_go(folder, quilts) -> GoExport  (a folder Looking Glass Go plays on its own)
    native_image(quilt, layout, calibration) -> uint8 (screenH, screenW, 3)
    virtual_lens_view(native, calibration, n_views, alpha_deg) -> image
    prepare_lens(calibration, n_views, side=None).view(native, alpha_deg)  # once per lens

No Qt here.
"""

from hol2lfd_qt.quilt.assemble import ToneMap, assemble, fit_view, split
from hol2lfd_qt.quilt.go import GoExport, export_go
from hol2lfd_qt.quilt.io import load_quilt, quilt_layout_of, save_quilt
from hol2lfd_qt.quilt.layout import QuiltLayout, tile_origin
from hol2lfd_qt.quilt.lens import (
    LensModel,
    prepare_lens,
    view_angle_deg,
    view_for_angle,
    virtual_lens_view,
)
from hol2lfd_qt.quilt.naming import QuiltName, parse_quilt_filename, quilt_filename
from hol2lfd_qt.quilt.native import native_image, view_index_map

__all__ = [
    "LensModel",
    "GoExport",
    "QuiltLayout",
    "QuiltName",
    "ToneMap",
    "assemble",
    "export_go",
    "fit_view",
    "load_quilt",
    "native_image",
    "parse_quilt_filename",
    "prepare_lens",
    "quilt_layout_of",
    "quilt_filename",
    "save_quilt",
    "split",
    "tile_origin",
    "view_angle_deg",
    "view_for_angle",
    "view_index_map",
    "virtual_lens_view",
]
