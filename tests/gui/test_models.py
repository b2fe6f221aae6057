"""The Qt-free side of the GUI: the session model and the display helpers."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from hol2lfd_qt.gui import models

pytestmark = pytest.mark.gui


def test_models_do_not_import_qt():
    code = (
        "import sys, hol2lfd_qt.gui.models\n"
        "print(','.join(m for m in sys.modules if m.startswith(('PySide6', 'shiboken6'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_session_quilts_are_named_items_and_a_new_hologram_keeps_them():
    from hol2lfd_qt.quilt import QuiltLayout

    m = models.SessionModel()
    seen = []
    m.on("quilt", lambda q: seen.append(("quilt", q is None)))
    m.on("result", lambda r: seen.append(("result", r is None)))
    m.set_result(object())
    lay = QuiltLayout(2, 1, 8, 4)
    first = m.add_quilt(models.QuiltItem("scene", "sweep", np.zeros((4, 8, 3), np.uint8), lay))
    second = m.add_quilt(models.QuiltItem("scene", "sweep", np.ones((4, 8, 3), np.uint8), lay))
    assert (first.name, second.name) == ("scene", "scene-2")  # never the same file name
    assert m.quilt is second.quilt and m.layout is lay
    m.set_hologram(None, None)  # a new hologram: its sweep result goes, the quilts stay
    assert m.result is None and m.quilt is second.quilt and len(m.quilts) == 2
    m.select_quilt(0)
    assert m.quilt is first.quilt
    assert seen == [
        ("result", False),
        ("quilt", False),
        ("quilt", False),
        ("result", True),
        ("quilt", False),
    ]


def test_colour_inputs_keep_one_channel_and_its_wavelength():
    from hol2lfd_qt.hologram import Hologram
    from hol2lfd_qt.io.nrsh_config import NRSHConfig

    rng = np.random.default_rng(1)
    field = rng.standard_normal((8, 8, 3)) + 1j * rng.standard_normal((8, 8, 3))
    holo = Hologram(field.astype(np.complex64), 0.4e-6, (640e-9, 532e-9, 473e-9))
    cfg = NRSHConfig(wlen=holo.wavelengths, pixel_pitch=holo.pitch)
    m = models.SessionModel()
    m.set_hologram(holo, cfg)
    m.colour = "G"
    h, c = m.colour_inputs()
    np.testing.assert_array_equal(h.field[:, :, 0], holo.field[:, :, 1])
    assert h.wavelengths == (532e-9,) and c.wlen == (532e-9,)
    assert m.colour_inputs()[0] is h  # cached: engines keyed by identity are reused
    m.colour = "rgb"
    assert m.colour_inputs() == (holo, cfg)


def test_dataset_card_memory_matches_the_field_size():
    rows = dict(
        models.dataset_card(
            width=4096,
            height=4096,
            channels=3,
            pitch_m=(4e-7, 4e-7),
            wavelengths_m=(640e-9, 532e-9, 473e-9),
        )
    )
    assert rows["Size"] == "4096 × 4096 px, 3 channel(s)"
    assert rows["Physical size"] == "1.638 × 1.638 mm"  # 4096 × 0.4 µm
    assert rows["Memory"].startswith("field 384.0 MiB")  # 4096² × 3 × 8 bytes


def test_split_pair_and_ranges():
    from hol2lfd_qt.gui.pages.input import split_pair
    from hol2lfd_qt.gui.pages.params import ranges_text

    assert split_pair(["/d/x_imag.exr", "/d/x_real.exr"]) == ("/d/x_real.exr", "/d/x_imag.exr")
    assert ranges_text([0, 1, 2, 5, 7, 8]) == "0–2, 5, 7–8"


def test_settings_file_comes_from_the_environment(tmp_path, monkeypatch):
    from hol2lfd_qt.gui.settings import Settings, settings_path

    monkeypatch.setenv("HOL2LFD_SETTINGS_FILE", str(tmp_path / "x.ini"))
    assert settings_path() == tmp_path / "x.ini"
    s = Settings()
    s.add_recent_pair("/a_real.exr", "/a_imag.exr")
    s.add_recent_pair("/b_real.exr", "/b_imag.exr")
    s.add_recent_pair("/a_real.exr", "/a_imag.exr")  # moves to the front, no duplicate
    s.sync()
    again = Settings()
    assert [d["real"] for d in again.recent_pairs()] == ["/a_real.exr", "/b_real.exr"]


def test_the_display_model_is_the_recipes_device_and_its_layout():
    from dataclasses import replace

    from hol2lfd_qt.app.recipe import Recipe
    from hol2lfd_qt.app.specs import QuiltSpec
    from hol2lfd_qt.io.nrsh_config import NRSHConfig
    from hol2lfd_qt.optics.params import SweepParams

    m = models.SessionModel()
    seen = []
    m.on("device", seen.append)
    m.config = NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6, 1e-6))
    m.params = SweepParams(distance_m=0.01, h_range_deg=(-27, 27), cols=11, rows=6)
    assert m.recipe().device is None and m.recipe().layout().width == 11 * 420
    m.set_device("Go")  # a display name is taken as its key
    m.set_device("go")  # unchanged: no event
    assert m.recipe().device == "go" and seen == ["go"]
    lay = m.recipe().layout()
    assert (lay.cols, lay.rows, lay.width, lay.height) == (11, 6, 4092, 4092)
    # a preset's own quilt size gives way to the model's
    m.preset = Recipe(name="p", config=m.config, sweep=m.params, quilt=QuiltSpec(4400, 3360))
    assert m.recipe().layout().width == 4092
    m.set_device("")  # a real Portrait unit: the preset's size again
    assert seen == ["go", None] and m.recipe().layout().width == 4400
    m.preset = replace(m.preset, device="go")  # a preset naming a model keeps it
    assert m.recipe().device == "go"


def test_a_recent_entry_of_another_age_or_a_hand_edit_reads_as_the_files_own(tmp_path, monkeypatch):
    """Entries saved before the variable and family were remembered, or edited by hand
    to hold something else, read as '' (the file's own) instead of failing later."""
    from hol2lfd_qt.gui.settings import Settings

    monkeypatch.setenv("HOL2LFD_SETTINGS_FILE", str(tmp_path / "x.ini"))
    s = Settings()
    s.set(
        "input/recent",
        [
            {"real": "/old.mat", "imag": "", "config": ""},
            {"real": "/odd.mat", "imag": "", "config": "", "variable": ["H"], "family": 3},
            {"real": "/new.mat", "imag": "", "config": "", "variable": "H", "family": "wut"},
        ],
    )
    got = [(d["real"], d["variable"], d["family"]) for d in s.recent_pairs()]
    assert got == [("/old.mat", "", ""), ("/odd.mat", "", ""), ("/new.mat", "H", "wut")]
