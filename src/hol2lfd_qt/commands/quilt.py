"""CLI commands on quilts: ``quilt`` (views → quilt) and ``interleave`` (quilt → native)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from hol2lfd_qt.app.devices import device_model, layout_for
from hol2lfd_qt.app.quilts import (
    export_go,
    load_quilt,
    native_image,
    quilt_filename,
    quilt_from_views,
    save_quilt,
    virtual_lens_view,
)
from hol2lfd_qt.errors import InputFileError, ParameterError
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.io.readfile import load_npy
from hol2lfd_qt.io.views import verify_views_folder
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.discovery import find_calibration
from hol2lfd_qt.lgp.models import get_model

PLAYLIST_NAME = "playlist.m3u"
_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".npy")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "quilt",
        help="assemble a folder of views into a quilt (<name>_qs<cols>x<rows>a<aspect>.png)",
    )
    p.add_argument("views_dir", type=Path, help="folder of views (uses views.json if present)")
    p.add_argument("--cols", type=int, help="tile columns (default: views.json, else 8)")
    p.add_argument("--rows", type=int, help="tile rows (default: views.json, else 6)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--tile", metavar="WxH", help="tile size in pixels (default 420x560)")
    size.add_argument("--thesis", action="store_true", help="1024x1024 tiles (8192x6144 for 8x6)")
    size.add_argument(
        "--device",
        metavar="MODEL",
        help="that model's default quilt (tiles, size, shown aspect; see devices --models), "
        "e.g. go: 11x6 tiles in 4092x4092 shown at 0.5625; other --cols/--rows get "
        "tiles of the model's tile size",
    )
    p.add_argument(
        "--fit",
        choices=["letterbox", "crop"],
        default="letterbox",
        help="keep the view's aspect with black bars or by cropping its centre",
    )
    p.add_argument(
        "--tone",
        choices=["full", "global"],
        default=None,
        help="one 8-bit mapping for all tiles: the dtype's full range, or the "
        "global min..max (default: global for 16-bit views, full otherwise)",
    )
    p.add_argument("--name", help="name stem of the output (default: hologram or folder name)")
    p.add_argument("-o", "--out", type=Path, help="output file (default: in VIEWS_DIR)")
    p.set_defaults(func=cmd_quilt)

    p = sub.add_parser(
        "interleave",
        help="compute the native (lenticular) panel image of a quilt for a display calibration",
    )
    p.add_argument("quilt", type=Path, help="quilt image (layout from its metadata or _qs name)")
    p.add_argument(
        "--calibration",
        help="visual.json, or 'mock' for the mock Portrait "
        "(default: the calibration drive / USB device found by discovery)",
    )
    p.add_argument(
        "--device",
        metavar="MODEL",
        help="use that model's template calibration (see devices --models) when no "
        "--calibration is given",
    )
    p.add_argument(
        "--view-angle",
        type=float,
        metavar="DEG",
        help="write what an eye at this horizontal angle sees (virtual lens) "
        "instead of the native image",
    )
    p.add_argument("-o", "--out", type=Path, required=True, help="output PNG")
    p.set_defaults(func=cmd_interleave)
    _register_export_go(sub)


def _register_export_go(sub) -> None:
    p = sub.add_parser(
        "export-go",
        help="write a folder Looking Glass Go plays without a computer (quilts, sidecars, "
        "playlist.m3u); copy its contents to the root of the Go's drive",
    )
    p.add_argument("out", type=Path, metavar="DIR", help="output folder (new or empty)")
    p.add_argument("quilts", type=Path, nargs="+", metavar="QUILT", help="quilt files, in order")
    p.add_argument("--duration", type=float, default=10.0, help="seconds per quilt (default 10)")
    p.add_argument("--zoom", type=float, default=1.0, help="zoom (default 1)")
    p.add_argument(
        "--display-focus",
        "--focus",
        dest="display_focus",
        type=float,
        default=0.0,
        help="the display's focus offset in the sidecars (default 0; --focus is the old spelling)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="allow a folder that is not empty (same-named files replaced, none deleted)",
    )
    p.set_defaults(func=cmd_export_go)


def _natural_key(path: Path):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", path.name)]


def read_view(path: Path):
    """A view image as uint8/uint16/float array (PNG 8/16 bit, other Pillow formats, .npy);
    an alpha channel is dropped."""
    image = _read_view(path)
    if image.ndim == 3 and image.shape[2] in (2, 4):
        image = image[:, :, : image.shape[2] - 1]
    return image


def _read_view(path: Path):
    import struct
    import zlib

    import numpy as np

    if not path.is_file():
        raise ParameterError(f"{path}: view file not found", field="views")
    try:
        if path.suffix.lower() == ".npy":
            return load_npy(path)
        if path.suffix.lower() == ".png":
            try:
                return read_png(path)
            except (ValueError, KeyError, TypeError, struct.error, zlib.error):
                pass  # interlaced, palette or damaged: Pillow reads it or says why
        from PIL import Image

        with Image.open(path) as img:
            if img.mode in ("I;16", "I;16B", "I;16L"):
                return np.asarray(img, dtype=np.uint16)
            return np.asarray(img.convert("RGB" if img.mode not in ("L",) else "L"))
    except InputFileError as err:  # says what is wrong with it, naming it
        raise ParameterError(f"cannot read view: {err}", field="views") from None
    except (OSError, ValueError) as err:
        raise ParameterError(f"{path}: cannot read view: {err}", field="views") from err


def collect_views(views_dir: Path) -> tuple[list[Path], dict]:
    """View files in quilt order, and the views.json document (``{}`` without one)."""

    if not views_dir.is_dir():
        raise ParameterError(f"{views_dir}: not a folder", field="views_dir")
    if (views_dir / "views.json").is_file():
        # validated (types, ranges) and every file checked against its recorded sha256,
        # so a folder mixing two runs is refused
        doc = verify_views_folder(views_dir)
        files = [views_dir / v["file"] for v in sorted(doc["views"], key=lambda v: v["index"])]
        return files, doc
    files = sorted(
        (
            p
            for p in views_dir.iterdir()
            if p.suffix.lower() in _IMAGE_SUFFIXES and "_qs" not in p.name
        ),
        key=_natural_key,
    )
    if not files:
        raise ParameterError(f"{views_dir}: no view images and no views.json", field="views")
    return files, {}


def _view_images(files: list[Path], doc: dict, layout, views_dir: Path) -> dict:
    """View index -> image. With views.json the indices are its own (skipped views
    missing, padded by :func:`~hol2lfd_qt.app.pipeline.tile_views`); without, the files
    in natural order must fill the quilt."""

    if doc.get("views"):
        indices = [int(v.get("index", 0)) for v in doc["views"]]
        indices.sort()
        skipped = len(doc.get("skipped") or [])
    else:
        indices, skipped = list(range(len(files))), 0
    if len(files) + skipped != layout.n_views or len(set(indices)) != len(indices):
        raise ParameterError(
            f"{views_dir}: {len(files)} views"
            + (f" and {skipped} skipped" if skipped else "")
            + f" for a {layout.cols}×{layout.rows} quilt ({layout.n_views} views)",
            field="views",
        )
    return {i: read_view(f) for i, f in zip(indices, files, strict=True)}


def _layout(args, doc: dict):
    """The quilt layout (:func:`hol2lfd_qt.app.quilts.layout_for`, the one rule): from
    ``--device``, else ``--cols/--rows`` (views.json, 8 × 6) and ``--tile``/``--thesis``
    (420 × 560)."""
    if args.device:
        model = device_model(args.device, field="--device", error=ParameterError).quilt
        cols = args.cols or int(doc.get("cols") or model.cols)
        rows = args.rows or int(doc.get("rows") or model.rows)
        return layout_for(cols, rows, args.device)
    cols = args.cols or int(doc.get("cols") or 8)
    rows = args.rows or int(doc.get("rows") or 6)
    if args.thesis:
        tile = (1024, 1024)
    elif args.tile:
        match = re.fullmatch(r"(\d+)[xX×](\d+)", args.tile)
        if not match:
            raise ParameterError(f"expected WxH, got {args.tile!r}", field="--tile")
        tile = (int(match[1]), int(match[2]))
    else:
        tile = (420, 560)
    return layout_for(cols, rows, width=cols * tile[0], height=rows * tile[1])


def cmd_quilt(args) -> int:
    files, doc = collect_views(args.views_dir)
    layout = _layout(args, doc)
    images = _view_images(files, doc, layout, args.views_dir)
    quilt = quilt_from_views(images, layout, fit=args.fit, tone=args.tone)
    name = args.name or (doc.get("hologram") or {}).get("name") or args.views_dir.resolve().name
    out = args.out or args.views_dir / quilt_filename(name, layout)
    metadata = {
        "views_dir": str(args.views_dir),
        "views": [f.name for f in files],
        "fit": args.fit,
        "tone": args.tone or "default",
    }
    if args.device:
        metadata["device"] = args.device
    for key in ("hologram", "config", "view", "engine", "distance_m", "aperture_deg"):
        if key in doc:
            metadata[key] = doc[key]
    if doc.get("views"):
        metadata["angles_deg"] = [
            [v.get("h_angle_deg"), v.get("v_angle_deg")]
            for v in sorted(doc["views"], key=lambda v: v.get("index", 0))
        ]
    path = save_quilt(out, quilt, layout, metadata)
    print(f"wrote {path} ({layout.cols}×{layout.rows} views, {layout.width}×{layout.height})")
    return 0


def cmd_interleave(args) -> int:
    from PIL import Image

    quilt, layout, _ = load_quilt(args.quilt)
    if args.calibration == "mock":
        cal = Calibration.portrait_mock()
    elif args.calibration:
        cal = Calibration.from_visual_json(Path(args.calibration))
    elif args.device:
        cal = get_model(args.device).calibration
    else:
        cal = find_calibration()
    image = native_image(quilt, layout, cal)
    if args.view_angle is not None:
        image = virtual_lens_view(image, cal, layout.n_views, args.view_angle)
    with atomic_path(args.out) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")
    what = (
        f"virtual-lens view at {args.view_angle:g}°"
        if args.view_angle is not None
        else "native image"
    )
    print(f"wrote {args.out} ({what}, {cal.screen_w}×{cal.screen_h})")
    return 0


def cmd_export_go(args) -> int:
    result = export_go(
        args.out,
        args.quilts,
        duration_s=args.duration,
        zoom=args.zoom,
        focus=args.display_focus,
        overwrite=args.overwrite,
    )
    print(f"wrote {result.folder}: {len(result.quilts)} quilts, sidecars and {PLAYLIST_NAME}")
    print("copy the folder's contents to the root of the Looking Glass Go's drive")
    return 0
