"""The quilt path keeps tiles, not full-size views: each view is fitted into its tile as
it is computed (run_sweep's ``reduce_image`` in a helper thread) and the quilt has the
bytes that ``assemble`` of the full views gives (letterbox and crop, a non-square pixel
layout, one colour, skipped views black)."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from tests.points_preset import write_points_preset

from hol2lfd_qt.app.pipeline import (
    quilt_from_sweep,
    quilt_from_tiles,
    run_recipe,
    run_recipe_staged,
    select_colour,
    tile_views,
    view_to_tile,
)
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.app.specs import QuiltSpec
from hol2lfd_qt.errors import Cancelled, ParameterError
from hol2lfd_qt.optics.sweep import run_sweep
from hol2lfd_qt.progress import CancelToken, drive
from hol2lfd_qt.quilt import QuiltLayout, assemble, tile_origin
from hol2lfd_qt.quilt.assemble import ToneMap, fit_tile, fit_view, place_tiles

#: (layout, fit, colour): square and non-square tile pixels, both fits, RGB and one colour
CASES = [
    (QuiltLayout(4, 1, 168, 56), "letterbox", "rgb"),
    (QuiltLayout(4, 1, 168, 56), "crop", "G"),
    (QuiltLayout(4, 1, 200, 60, quilt_aspect=0.5), "letterbox", "G"),
    (QuiltLayout(4, 1, 200, 60, quilt_aspect=1.6), "crop", "rgb"),
    (QuiltLayout(2, 2, 90, 146, quilt_aspect=0.75), "letterbox", "B"),
]


@pytest.fixture(scope="module")
def recipe(tmp_path_factory):
    """The shared points preset: 4 views, views 0 and 3 skipped (out of bounds)."""
    d = tmp_path_factory.mktemp("tiles")
    path = write_points_preset(d, d / "data")
    return load_preset(path).with_files(d / "data")


@pytest.fixture(scope="module")
def full(recipe):
    """The preset's sweep with its full-size views."""
    res = drive(run_recipe(recipe, write_quilt=False))
    assert res.sweep.skipped == [0, 3] and not res.tiles
    return res


def _assemble_before(views, layout, fit):
    """``assemble`` as it was before the split (float views, full tone map), written out:
    tone map, fit_view, clip, round, place -- the reference the tile path must match."""
    quilt = np.zeros((layout.height, layout.width, 3), np.uint8)
    tw, th = layout.tile_width, layout.tile_height
    for i, view in enumerate(views):
        view = view if view.ndim == 3 else view[:, :, None]
        tile = fit_view(
            ToneMap(0.0, 1.0).apply(view), tw, th, fit=fit, pixel_aspect=layout.pixel_aspect
        )
        np.clip(tile, 0.0, 1.0, out=tile)
        x, y = tile_origin(i, layout)
        quilt[y : y + th, x : x + tw] = np.rint(tile * np.float32(255.0)).astype(np.uint8)
    return quilt


def _ids(case):
    lay, fit, colour = case
    return f"{lay.cols}x{lay.rows}-pa{lay.pixel_aspect:.3f}-{fit}-{colour}"


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_tiles_made_during_the_sweep_give_the_bytes_of_assemble(recipe, full, case):
    layout, fit, colour = case
    holo, cfg = select_colour(full.hologram, recipe.config, "rgb")
    tiled = drive(
        run_sweep(
            holo, cfg, recipe.sweep, reduce_image=view_to_tile(layout, colour=colour, fit=fit)
        )
    )
    want = quilt_from_sweep(full.sweep, layout, colour=colour, fit=fit)
    c = {"R": 0, "G": 1, "B": 2}.get(colour)
    views = {v.index: v.image if c is None else v.image[:, :, c] for v in full.sweep.views}
    assert np.array_equal(want, assemble(tile_views(views, 4), layout, fit=fit))
    assert want.tobytes() == _assemble_before(tile_views(views, 4), layout, fit).tobytes()
    got = quilt_from_tiles(tiled, layout)
    assert got.tobytes() == want.tobytes()
    channels = 3 if c is None else 1
    assert {v.image.shape for v in tiled.views} == {
        (layout.tile_height, layout.tile_width, channels)
    }
    tw, th = layout.tile_width, layout.tile_height
    for i in (0, 3):  # skipped views: black tiles
        x, y = tile_origin(i, layout)
        assert not got[y : y + th, x : x + tw].any()
    assert got.max() > 100


@pytest.mark.parametrize("fit", ["letterbox", "crop"])
@pytest.mark.parametrize("aspect", [None, 0.55, 1.9])
def test_fit_tile_then_place_tiles_is_assemble_for_rough_views(fit, aspect):
    """Noise of odd sizes, grey and RGB: any difference in the float ops would show."""
    rng = np.random.default_rng(7)
    layout = QuiltLayout(3, 2, 111, 94, quilt_aspect=aspect)
    shapes = [(37, 53, 3), (37, 53, 3), (61, 29, 3), (37, 53, 3), (45, 45, 3), (37, 53, 3)]
    views = [rng.random(s, dtype=np.float32) for s in shapes]
    views[4] = np.zeros_like(views[4])  # a black (skipped) view
    tiles = [fit_tile(v, layout, fit=fit, index=i) for i, v in enumerate(views)]
    want = assemble(views, layout, fit=fit).tobytes()
    assert place_tiles(tiles, layout).tobytes() == want
    assert _assemble_before(views, layout, fit).tobytes() == want
    grey = [v[:, :, 1] for v in views]
    tiles = [fit_tile(v, layout, fit=fit) for v in grey]
    assert place_tiles(tiles, layout).tobytes() == assemble(grey, layout, fit=fit).tobytes()
    u8 = [np.rint(t * 255).astype(np.uint8) for t in tiles]
    assert place_tiles(u8, layout).tobytes() == assemble(grey, layout, fit=fit).tobytes()


def test_place_tiles_refuses_a_wrong_count_or_size():
    layout = QuiltLayout(2, 1, 20, 10)
    tile = np.zeros((10, 10, 3), np.float32)
    with pytest.raises(ParameterError, match="got 1 tiles"):
        place_tiles([tile], layout)
    with pytest.raises(ParameterError, match="tile 1 has shape"):
        place_tiles([tile, np.zeros((10, 11, 3), np.float32)], layout)
    with pytest.raises(ParameterError, match="expected one of"):
        fit_tile(tile, layout, fit="stretch")
    with pytest.raises(ParameterError, match="expected one of"):
        view_to_tile(layout, fit="stretch")


@pytest.mark.parametrize("colour, fit", [("rgb", "letterbox"), ("G", "crop")])
def test_quilt_run_keeps_only_tiles_and_the_same_quilt(recipe, colour, fit):
    job = recipe.replace(colour=colour, quilt=QuiltSpec(width=168, height=56, fit=fit))
    lay = job.layout()
    kept = drive(run_recipe(job, keep_views=True))
    tiled = drive(run_recipe(job))
    assert tiled.tiles and not kept.tiles
    assert tiled.quilt.tobytes() == kept.quilt.tobytes()
    tile = (lay.tile_height, lay.tile_width)
    assert all(v.image.shape[:2] == tile for v in tiled.sweep.views)
    assert all(v.image.shape[:2] != tile for v in kept.sweep.views)  # full views: larger
    assert [v.index for v in tiled.sweep.views] == [1, 2]
    assert tiled.sweep.clip == kept.sweep.clip


def test_quilt_only_files_keep_tiles_and_full_view_files_stay_full(recipe, full, tmp_path):
    """As ``hol2lfd sweep --quilt-only`` and ``--quilt`` run it (staged)."""
    only = drive(run_recipe_staged(recipe, tmp_path / "only", write_views=False))
    lay = only.layout
    assert only.tiles and {v.image.shape[:2] for v in only.sweep.views} == {
        (lay.tile_height, lay.tile_width)
    }
    both = drive(run_recipe_staged(recipe, tmp_path / "both", write_views=True))
    assert both.tiles
    assert (tmp_path / "only" / only.files["quilt"].name).read_bytes() == (
        both.files["quilt"].read_bytes()
    )
    from hol2lfd_qt.io.png import read_png

    pngs = sorted(p for p in both.files["views"].parent.glob("*.png") if p != both.files["quilt"])
    shapes = {read_png(p).shape[:2] for p in pngs}
    assert len(pngs) == 2 and shapes == {full.sweep.views[0].image.shape[:2]}


def test_a_views_only_run_keeps_no_image_and_writes_full_views(recipe, tmp_path):
    """As ``hol2lfd sweep`` (no quilt) runs it: the files have the views, memory none."""
    from hol2lfd_qt.io.png import read_png

    kw = dict(write_views=True, write_quilt=False)
    bare = drive(run_recipe_staged(recipe, tmp_path / "bare", **kw))
    kept = drive(run_recipe_staged(recipe, tmp_path / "kept", keep_views=True, **kw))
    assert not bare.tiles and {v.image.shape for v in bare.sweep.views} == {(0, 0, 3)}
    assert all(v.image.ndim == 3 and v.image.shape[0] > 1 for v in kept.sweep.views)
    names = sorted(p.name for p in (tmp_path / "bare").glob("*.png"))
    assert len(names) == 2 and names == sorted(p.name for p in (tmp_path / "kept").glob("*.png"))
    for name in names:
        a, b = (read_png(tmp_path / d / name) for d in ("bare", "kept"))
        assert a.shape[:2] == kept.sweep.views[0].image.shape[:2] and np.array_equal(a, b)
    with pytest.raises(ParameterError):  # nothing left to quilt: an error, not a wrong quilt
        quilt_from_sweep(bare.sweep, bare.layout)


def test_a_failing_tile_ends_the_sweep_and_its_thread(recipe, full):
    holo, cfg = full.hologram, recipe.config

    def broken(_image):
        raise MemoryError("no memory for the tile")

    with pytest.raises(MemoryError, match="no memory for the tile"):
        drive(run_sweep(holo, cfg, recipe.sweep, reduce_image=broken))
    assert not [t for t in threading.enumerate() if t.name.startswith("hol2lfd-tile")]


def test_cancel_with_a_tile_in_flight_stops_the_thread(recipe, full):
    tok = CancelToken()
    lay = recipe.layout()
    gen = run_sweep(
        full.hologram, recipe.config, recipe.sweep, cancel=tok, reduce_image=view_to_tile(lay)
    )
    with pytest.raises(Cancelled):
        for ev in gen:
            if ev.stage == "view":
                tok.cancel()
    assert not [t for t in threading.enumerate() if t.name.startswith("hol2lfd-tile")]
