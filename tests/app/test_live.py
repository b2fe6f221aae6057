"""The live quilt (app.live): coarse then full quilts on a display, in order, a newer
change cancelling the one in flight, the full quilt the batch quilt's bytes, tile i the
view the Preview slider shows at θ_i, the engine kept while only angles change, the
Bridge's temporary files removed. 128² two-point hologram, no timed assertions."""

from __future__ import annotations

import io
import tempfile
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image
from tests.points_preset import write_points_preset

from hol2lfd_qt.app.live import LiveSession, apply_change, parse_change
from hol2lfd_qt.app.live_render import (
    LiveRenderer,
    coarse_indices,
    nearest_view,
    tile_angles,
    tile_for_angle,
)
from hol2lfd_qt.app.pipeline import run_recipe
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.progress import drive
from hol2lfd_qt.quilt import split


@pytest.fixture(scope="module")
def recipe(tmp_path_factory):
    """The points preset as a 16-view (8 × 2) sweep over ±20° (every view fits)."""
    d = tmp_path_factory.mktemp("live")
    r = load_preset(write_points_preset(d, d / "data")).with_files(d / "data")
    return r.with_sweep(h_range_deg=(-20.0, 20.0), cols=8, rows=2, skip_out_of_bounds=False)


@pytest.fixture(scope="module")
def hologram(recipe):
    from hol2lfd_qt.app.loading import load_hologram

    return load_hologram(recipe)


class Recorder:
    """A display that keeps what it is shown; ``gate`` (an Event) holds the first show."""

    transport = "recorder"

    def __init__(self, gate: threading.Event | None = None):
        self.shown: list[np.ndarray] = []
        self.gate = gate
        self.waiting = threading.Event()

    def show(self, quilt, layout):
        self.shown.append(np.array(quilt))
        if self.gate is not None and len(self.shown) == 1:
            self.waiting.set()
            assert self.gate.wait(60)


def batch_quilt(recipe, hologram):
    return drive(run_recipe(recipe, hologram=hologram)).quilt


def test_coarse_then_full_on_the_mock_service_and_the_full_quilt_is_the_batch_quilt(
    recipe, hologram
):
    from hol2lfd_qt.lgp.mock import MockService
    from hol2lfd_qt.lgp.service import ServiceDisplay

    with MockService() as mock, ServiceDisplay(mock.address) as display:
        with LiveSession(recipe, display, hologram=hologram, coarse_views=4, coarse_scale=1) as s:
            events = s.wait(s.submit(), timeout=120)
        shown = [np.asarray(Image.open(io.BytesIO(r.bin))) for r in mock.shown]
    assert [e.kind for e in events] == ["coarse", "full"]
    coarse, full = (e.quilt for e in events)
    assert np.array_equal(full.quilt, batch_quilt(recipe, hologram))  # same bytes
    assert coarse.views == tuple(coarse_indices(16, 4)) == (0, 5, 10, 15)
    assert full.tile_view == tuple(range(16))
    tiles_c, tiles_f = split(coarse.quilt, full.layout), split(full.quilt, full.layout)
    for i in range(16):  # a coarse tile is the full tile of its nearest computed view
        assert coarse.tile_view[i] == nearest_view(i, [0, 5, 10, 15])
        assert np.array_equal(tiles_c[i], tiles_f[coarse.tile_view[i]])
    assert not np.array_equal(coarse.quilt, full.quilt)
    assert len(shown) == 2 and np.array_equal(shown[1], full.quilt)  # stored PNG, decoded
    assert np.array_equal(shown[0], coarse.quilt)


def test_progress_counts_the_full_quilts_views_without_adding_events(recipe, hologram):
    """``on_progress`` tells each view of the full quilt as it is computed (the coarse
    quilt's 4 count as done), in order, for the change that computes them; the events
    stay coarse then full."""
    calls = []
    with LiveSession(
        recipe,
        Recorder(),
        hologram=hologram,
        coarse_views=4,
        on_progress=lambda *a: calls.append(a),
    ) as s:
        change = s.submit()
        events = s.wait(change, timeout=120)
    assert [e.kind for e in events] == ["coarse", "full"]
    assert calls == [(change, done, 16) for done in range(5, 17)]


def test_the_coarse_quilt_is_half_size_by_default_and_the_full_one_unchanged(recipe, hologram):
    display = Recorder()
    with LiveSession(recipe, display, hologram=hologram, coarse_views=4) as s:
        events = s.wait(s.submit(), timeout=120)
    coarse, full = (e.quilt for e in events)
    assert full.layout == recipe.layout()
    assert np.array_equal(full.quilt, batch_quilt(recipe, hologram))
    lay = coarse.layout
    assert (lay.cols, lay.rows) == (full.layout.cols, full.layout.rows)
    assert (lay.tile_width, lay.tile_height) == (
        full.layout.tile_width // 2,
        full.layout.tile_height // 2,
    )
    assert lay.aspect == pytest.approx(full.layout.aspect)
    assert coarse.quilt.shape == (lay.height, lay.width, 3)
    assert f"{lay.tile_width}×{lay.tile_height} tiles" in events[0].message
    tiles = split(coarse.quilt, lay)
    for i in range(16):  # each tile repeats its nearest computed view's
        assert np.array_equal(tiles[i], tiles[coarse.tile_view[i]])
    assert len({tiles[v].tobytes() for v in coarse.views}) == 4
    assert [q.shape for q in display.shown] == [coarse.quilt.shape, full.quilt.shape]


def test_tile_i_is_the_view_the_preview_slider_shows_at_theta_i(recipe, hologram):
    from hol2lfd_qt.optics.kernels.postprocess import apply_clip, clip_levels
    from hol2lfd_qt.quilt.assemble import fit_tile

    angles = tile_angles(recipe)
    assert angles[0][0] == -20.0 and angles[-1][0] == 20.0
    assert [tile_for_angle(recipe, a[0]) for a in angles] == list(range(16))
    assert tile_for_angle(recipe, -90.0) == 0 and tile_for_angle(recipe, 90.0) == 15
    renderer = LiveRenderer(hologram, coarse_views=0)
    try:
        (full,) = list(renderer.render(recipe))
        engine = renderer.engine(recipe)
        config = renderer.selected(recipe)[1]
        tiles = split(full.quilt, full.layout)
        levels = None
        for i in (0, 3, 15):  # view 0 first: its clip levels are the quilt's
            theta, phi = angles[i]
            img = drive(
                engine.iter_view_image(
                    h_angle_deg=theta, v_angle_deg=phi, aperture_deg=6.0, view="perspective"
                )
            ).image
            levels = clip_levels(img, config) if levels is None else levels
            tile = fit_tile(apply_clip(img, levels, config), full.layout)
            assert np.array_equal(np.rint(tile * np.float32(255)).astype(np.uint8), tiles[i])
        assert set(full.timings) == {"engine_s", "fit_s", "place_s"}
    finally:
        renderer.close()


def test_a_newer_change_cancels_the_one_in_flight_and_stale_quilts_never_follow(recipe, hologram):
    gate = threading.Event()
    display = Recorder(gate)
    with LiveSession(recipe, display, hologram=hologram, coarse_views=4) as s:
        first = s.submit(label="start")
        assert display.waiting.wait(120)  # change 1's coarse quilt is being shown
        second = s.change("aperture_deg=4")  # never starts: superseded by the third
        third = s.change("h_range_deg=-15,15")
        gate.set()
        events = s.wait(third, timeout=120)
    kinds = [(e.change, e.kind) for e in events]
    assert kinds == [
        (first, "coarse"),
        (first, "cancelled"),
        (second, "cancelled"),
        (third, "coarse"),
        (third, "full"),
    ]
    assert events[-1].label == "h_range_deg=-15,15"
    assert events[-1].recipe.sweep.h_range_deg == (-15.0, 15.0)
    assert events[-1].recipe.sweep.aperture_deg == 4.0  # changes accumulate
    assert len(display.shown) == 3  # change 1 coarse, change 3 coarse and full
    assert np.array_equal(display.shown[-1], events[-1].quilt.quilt)
    assert np.array_equal(
        display.shown[-1], batch_quilt(events[-1].recipe, hologram)
    )  # the newest change's full quilt, nothing stale after it


def test_the_hologram_is_read_once_and_the_engine_kept_while_only_angles_change(
    recipe, monkeypatch
):
    """Orthographic angle/ψ/layout changes keep the engine; perspective angle changes and
    distance changes make a new one; every full quilt is the batch quilt's bytes."""
    import hol2lfd_qt.app.loading as loading

    reads = []
    real_load = loading.load_hologram

    def counting(r, data_dir=None):
        reads.append(r)
        return real_load(r, data_dir)

    monkeypatch.setattr(loading, "load_hologram", counting)
    with LiveSession(recipe.with_sweep(view="orthographic"), Recorder(), coarse_views=3) as s:
        s.wait(s.submit(), timeout=120)
        made = []
        for line in (
            "h_range_deg=-10,10",
            "aperture_deg=5",
            "h_range_deg=-20,20",
            "cols=4",
            "fit=crop",
            "view=perspective",
            "h_range_deg=-10,10",
            "aperture_deg=6",
            f"distance_m={recipe.sweep.distance_m * 1.05!r}",
            "view=orthographic",
            "h_range_deg=-5,5",
        ):
            events = s.wait(s.change(line), timeout=120)
            assert events[-1].kind == "full", events[-1].message
            batch = batch_quilt(events[-1].recipe, s.hologram)  # a fresh engine there
            assert np.array_equal(events[-1].quilt.quilt, batch), line
            made.append(s.renderer.engines_made)
    # a new engine for a new view model or distance only: a perspective angle or ψ change
    # makes the kept engine forget its sizes, and its quilt is still the batch's bytes
    assert made == [1, 1, 1, 1, 1, 2, 2, 2, 3, 4, 4]
    assert len(reads) == 1


def test_bad_changes_name_the_field_and_the_session_goes_on(recipe, hologram):
    for line, name in (
        ("aperture_deg=95", "aperture_deg"),
        ("h_range_deg=-10", "h_range_deg"),
        ("view=sideways", "view"),
        ("cols=two", "cols"),
        ("colour=purple", "colour"),
        ("bogus=1", "bogus"),
        ("distance_m", "change"),
    ):
        with pytest.raises(ParameterError) as err:
            parse_change(line)
        assert str(err.value).startswith(f"{name}:") and "\n" not in str(err.value)
    assert parse_change("") is None and parse_change("# a note") is None
    assert parse_change("grid=on") == ("grid", True)
    assert apply_change(recipe, "fit", "crop").quilt.fit == "crop"
    with LiveSession(recipe, Recorder(), hologram=hologram, coarse_views=0) as s:
        with pytest.raises(ParameterError):
            s.change("aperture_deg=-1")
        bad = s.change("h_range_deg=-80,80")  # views leave the hologram: an error event
        events = s.wait(bad, timeout=120)
        assert events[-1].kind == "error" and "\n" not in events[-1].message
        good = s.change("h_range_deg=-10,10")
        assert s.wait(good, timeout=120)[-1].kind == "full"


def test_the_bridge_gets_temporary_files_that_are_removed(recipe, hologram, tmp_path, monkeypatch):
    from hol2lfd_qt.lgp.bridge import BridgeDisplay
    from hol2lfd_qt.lgp.mock import MockBridge

    monkeypatch.chdir(tmp_path)
    with MockBridge() as bridge, BridgeDisplay(bridge.address) as display:
        with LiveSession(recipe, display, hologram=hologram, coarse_views=4) as s:
            s.wait(s.submit(), timeout=120)
            s.change("focus=0.25")
            events = s.wait(s.change("zoom=1.5"), timeout=120)
            folder = s.sink.folder
            assert folder is not None and list(folder.iterdir()) == [s.sink.shown_file]
            assert folder.parent == Path(tempfile.gettempdir())
            assert s.sink.shown_file.name.endswith("z1.5f0.25.png")
            shown = np.asarray(Image.open(s.sink.shown_file))
            assert np.array_equal(shown, events[-1].quilt.quilt)
        uris = [e["uri"] for entries in bridge.playlists.values() for e in entries]
        uris += [b["uri"] for name, b in bridge.calls if name == "insert_playlist_entry"]
    assert uris and all(Path(u).parent == folder for u in uris)
    assert not folder.exists()  # removed on close
    assert list(tmp_path.iterdir()) == []  # nothing in the user's folder


def test_the_events_generator_ends_after_close_with_every_event(recipe, hologram):
    display = Recorder()
    s = LiveSession(recipe, display, hologram=hologram, coarse_views=4)
    got = []
    reader = threading.Thread(target=lambda: got.extend(s.events(poll_s=0.05)))
    reader.start()
    s.submit(label="one")
    s.change("aperture_deg=5")
    # the reader takes the events: wait for the newest change's full quilt
    for _ in range(2400):  # at most two minutes
        if any(e.kind == "full" and e.change == 2 for e in got):
            break
        reader.join(0.05)
    s.close()
    reader.join(60)
    assert not reader.is_alive()
    assert got[-1].kind == "full" and got[-1].change == 2
    assert [e.change for e in got] == sorted(e.change for e in got)  # in order
    assert len(display.shown) == sum(e.kind in ("coarse", "full") for e in got)


def test_without_a_display_the_caller_shows_the_event_quilts(recipe, hologram):
    """The window's way (its widgets live in the GUI thread): display None, events only."""
    with LiveSession(recipe, None, hologram=hologram, coarse_views=4) as s:
        events = s.wait(s.submit(), timeout=120)
        assert s.sink.folder is None  # no file either
    assert [e.kind for e in events] == ["coarse", "full"]
    assert np.array_equal(events[-1].quilt.quilt, batch_quilt(recipe, hologram))


def test_not_exact_keeps_the_perspective_engine_and_says_so(recipe, hologram):
    with LiveSession(recipe, Recorder(), hologram=hologram, coarse_views=0, exact=False) as s:
        s.wait(s.submit(), timeout=120)
        events = s.wait(s.change("h_range_deg=-10,10"), timeout=120)
        assert s.renderer.engines_made == 1
    assert "kept engine" in events[-1].message
    batch = batch_quilt(events[-1].recipe, hologram).astype(int)
    diff = np.abs(events[-1].quilt.quilt.astype(int) - batch)
    assert diff.mean() < 2.0  # the same views, up to the kept grid's rounding


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(
        st.text(max_size=80),
        st.builds(
            lambda n, v: f"{n}={v}",
            st.sampled_from(
                [
                    "distance_m",
                    "h_range_deg",
                    "cols",
                    "grid",
                    "view",
                    "colour",
                    "fit",
                    "focus",
                    "aperture_deg",
                    "x",
                ]
            ),
            st.text(max_size=30),
        ),
    )
)
def test_any_change_line_is_a_change_or_one_line_naming_its_field(line):
    try:
        parsed = parse_change(line)
    except ParameterError as err:
        text = str(err)
        assert "\n" not in text.strip() and ": " in text
        return
    if parsed is not None:
        name, _value = parsed
        assert line.strip().replace("color", "colour", 1).startswith(name) or name == "colour"
