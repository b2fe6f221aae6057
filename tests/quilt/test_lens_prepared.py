"""The prepared virtual lens (LensModel): the same picture as the lens computed from
scratch, for every panel kind, angle and sampling step; and what an eye sees with it."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.models import get_model
from hol2lfd_qt.quilt import QuiltLayout, native_image, tile_origin
from hol2lfd_qt.quilt.lens import (
    _AMBIGUOUS,
    LensModel,
    _phase_at,
    prepare_lens,
    view_angle_deg,
    virtual_lens_view,
    virtual_lens_view_reference,
)
from hol2lfd_qt.quilt.native import cell_map, view_phase


def small(key: str, divisor: int) -> Calibration:
    """A model's template calibration on a panel ``divisor`` times smaller each way."""
    cal = get_model(key).calibration
    return cal.replace(screen_w=cal.screen_w // divisor, screen_h=cal.screen_h // divisor)


PORTRAIT = Calibration.portrait_mock().replace(screen_w=192, screen_h=256)
#: Portrait (no subpixel cells, 48 views), Go (66 views, 54°), Gen3 16″ portrait and
#: landscape (subpixel cells, cell pattern modes 4 and 2), and Portrait variants
CALIBRATIONS = {
    "portrait": (PORTRAIT, 48),
    "portrait-no-inv": (PORTRAIT.replace(inv_view=False), 48),
    "portrait-flip-x": (PORTRAIT.replace(flip_image_x=True), 48),
    "portrait-flip-subp": (PORTRAIT.replace(flip_subp=True, slope=5.3, center=0.2), 48),
    "go": (small("go", 10), 66),
    "gen3-portrait": (small("gen3-16-portrait", 20), 66),
    "gen3-landscape": (small("gen3-16-landscape", 20), 66),
}


def random_native(cal, dtype=np.uint8, seed=0):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 256, (cal.screen_h, cal.screen_w, 3)).astype(dtype)


def angles(cal, n):
    """View angles (first, a middle one, last), angles between views and beyond the cone."""
    cone = cal.view_cone_deg
    at = [view_angle_deg(k, view_cone_deg=cone, n_views=n) for k in (0, 1, n // 2, n - 1)]
    return at + [0.37 * cone / n, -0.2 * cone, 0.49 * cone, -cone, 2 * cone]


@pytest.mark.parametrize("name", sorted(CALIBRATIONS))
@pytest.mark.parametrize("step", [1, 2, 3])
def test_prepared_lens_equals_the_lens_from_scratch(name, step):
    cal, n = CALIBRATIONS[name]
    native = random_native(cal)
    model = LensModel(cal, n, step=step)
    for alpha in angles(cal, n):
        expected = virtual_lens_view_reference(native, cal, n, alpha)[::step, ::step]
        got = model.view(native, alpha)
        assert got.shape == model.shape == expected.shape
        mismatched = int((got != expected).sum())
        assert mismatched == 0, f"{name} step {step} α {alpha:.2f}: {mismatched} samples"


@pytest.mark.parametrize("name", ["portrait", "go", "gen3-portrait", "gen3-landscape"])
def test_every_sample_computed_exactly_when_no_bin_is_trusted(name):
    """The exact path (used for ambiguous bins and the panel's edges) alone gives the
    reference's picture too; and the lookup tables alone are not the whole story: some
    bins of every model are ambiguous."""
    cal, n = CALIBRATIONS[name]
    native = random_native(cal, seed=1)
    model = LensModel(cal, n)
    assert (model._lut == _AMBIGUOUS).any()
    model._lut[:] = _AMBIGUOUS
    for k in (0, n // 3, n - 1):
        alpha = view_angle_deg(k, view_cone_deg=cal.view_cone_deg, n_views=n)
        expected = virtual_lens_view_reference(native, cal, n, alpha)
        assert np.array_equal(model.view(native, alpha), expected)


def test_a_wrong_table_entry_is_seen():
    """The equality checks can fail: one wrong lookup entry changes the picture."""
    cal, n = CALIBRATIONS["portrait"]
    native = random_native(cal, seed=2)
    model = LensModel(cal, n)
    alpha = view_angle_deg(20, view_cone_deg=cal.view_cone_deg, n_views=n)
    key = model._pre + (2 * 20 + 1) * (model._p // 2)
    sample = np.flatnonzero(model._lut.take(key) != _AMBIGUOUS)[1000]
    model._lut[key.reshape(-1)[sample]] += 3  # the next pixel over
    got = model.view(native, alpha)
    assert not np.array_equal(got, virtual_lens_view_reference(native, cal, n, alpha))


@pytest.mark.parametrize("name", sorted(CALIBRATIONS))
def test_phases_at_some_pixels_equal_the_whole_panels(name):
    cal, _ = CALIBRATIONS[name]
    rng = np.random.default_rng(3)
    rows = rng.integers(0, cal.screen_h, 500)
    cols = rng.integers(0, cal.screen_w, 500)
    cells = cell_map(cal)
    for ch in range(3):
        whole = view_phase(cal, ch, cells)
        assert np.array_equal(_phase_at(cal, ch, rows, cols), whole[rows, cols])


def test_virtual_lens_view_is_the_reference_and_keeps_the_dtype():
    cal, n = CALIBRATIONS["gen3-landscape"]
    native = random_native(cal, dtype=np.uint16, seed=4) * 200
    for alpha in angles(cal, n)[:4]:
        got = virtual_lens_view(native, cal, n, alpha)
        assert got.dtype == np.uint16
        assert np.array_equal(got, virtual_lens_view_reference(native, cal, n, alpha))


def constant_view_quilt(layout):
    """Tile k is the flat colour k (per-channel values unique to k)."""
    quilt = np.zeros((layout.height, layout.width, 3), np.uint8)
    colours = np.array([(3 * i + 3, 250 - 3 * i, 2 * i + 50) for i in range(layout.n_views)])
    for i in range(layout.n_views):
        x, y = tile_origin(i, layout)
        quilt[y : y + layout.tile_height, x : x + layout.tile_width] = colours[i]
    return quilt, colours


@pytest.mark.parametrize("name", ["portrait", "go", "gen3-portrait", "gen3-landscape"])
@pytest.mark.parametrize("side", [None, 100])
def test_at_the_angle_of_view_k_the_eye_sees_colour_k(name, side):
    cal, n = CALIBRATIONS[name]
    rows, cols = {48: (6, 8), 66: (6, 11)}[n]
    layout = QuiltLayout(cols, rows, cols * 8, rows * 8, quilt_aspect=cal.aspect)
    quilt, colours = constant_view_quilt(layout)
    native = native_image(quilt, layout, cal)
    model = prepare_lens(cal, layout, side=side)
    for k in (0, 1, n // 2, n - 1):
        alpha = view_angle_deg(k, view_cone_deg=cal.view_cone_deg, n_views=n)
        seen = model.view(native, alpha)
        fraction = (seen == colours[k]).all(axis=-1).mean()
        assert fraction >= 0.95, f"{name} view {k}: only {fraction:.3f} of pixels show it"
        # and not its neighbour's colour
        other = k - 1 if k else 1
        assert (seen == colours[other]).all(axis=-1).mean() < 0.05


def test_side_samples_like_the_pages_shrink():
    """``side`` picks every ``ceil(max(H, W) / side)``-th row and column."""
    cal, n = CALIBRATIONS["portrait"]  # 192 × 256
    assert prepare_lens(cal, n, side=128).step == 2
    assert prepare_lens(cal, n, side=100).step == 3
    assert prepare_lens(cal, n, side=256).step == 1
    assert prepare_lens(cal, n).shape == (256, 192, 3)
    assert prepare_lens(cal, n, side=100).shape == (86, 64, 3)
    assert prepare_lens(cal, n, side=100) is prepare_lens(cal, n, side=100)  # kept


def test_memory_stays_within_the_stated_bound():
    """The class docstring's figures: 4 bytes per sample, 4 per sampled pixel,
    (3·cell classes + 1)·2Q·4 bytes of tables, about 28 bytes per edge sample (plus each
    edge group's small table); and no per-view maps."""
    from hol2lfd_qt.quilt.lens import search_window
    from hol2lfd_qt.quilt.native import cell_periods

    cal, n = CALIBRATIONS["gen3-portrait"]
    py, px = cell_periods(cal)
    window = len(search_window(cal, n))
    for step in (1, 2):
        model = LensModel(cal, n, step=step)
        samples = int(np.prod(model.shape))
        assert model._pre.nbytes == 4 * samples
        assert model._rowcol.nbytes == 4 * samples // 3
        assert model._lut.nbytes == (3 * py * px + 1) * 2 * model._q * 4
        edge = sum(len(g[0]) for g in model._border)
        per_edge = sum(g[0].nbytes + g[1].nbytes + g[4].nbytes for g in model._border)
        tables = sum(g[2].nbytes + g[3].nbytes for g in model._border)
        assert per_edge <= 28 * edge
        assert tables <= 12 * (window + 2) * len(model._border)
        assert edge < 0.2 * samples


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: LensModel(PORTRAIT, 0), "n_views"),
        (lambda: LensModel(PORTRAIT, 48, step=0), "step"),
        (lambda: prepare_lens(PORTRAIT, 48, side=0), "side"),
        (lambda: prepare_lens(PORTRAIT, 48).view(np.zeros((10, 10, 3)), 0.0), "native"),
        (
            lambda: prepare_lens(PORTRAIT, 48).view(np.zeros((256, 192, 3)), float("nan")),
            "alpha_deg",
        ),
        (lambda: virtual_lens_view(np.zeros((256, 192, 3)), PORTRAIT, 0, 0.0), "n_views"),
    ],
)
def test_bad_input_is_refused_by_name(call, field):
    with pytest.raises(ParameterError) as err:
        call()
    assert err.value.field == field


def test_the_quilt_pages_picture_is_the_shrunk_lens_from_scratch(monkeypatch):
    """gui.display_jobs.lens_view (the prepared lens, sampled) gives the picture it gave
    before: the full lens from scratch, shrunk by striding."""
    from hol2lfd_qt.gui import display_jobs

    for name in ("portrait", "gen3-landscape"):
        cal, n = CALIBRATIONS[name]
        native = random_native(cal, seed=5)
        for side in (100, 1024):
            monkeypatch.setattr(display_jobs, "LENS_SIDE", side)
            for alpha in angles(cal, n)[:3]:
                full = virtual_lens_view_reference(native, cal, n, alpha)
                before = display_jobs.shrink(full, side)
                assert np.array_equal(display_jobs.lens_view(native, cal, n, alpha), before)
