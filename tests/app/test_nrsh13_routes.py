"""NRSH 13 in every route: presets and job files carry the ``[nrsh]`` table, ``sweep``
(``run_recipe``) runs the steps the config, family or options need on the reference
engine (``auto``; the log says why) and refuses ``--engine fast`` in one line; ``sweep``
takes ``--resize-fun/--target-res/--clip-min/--clip-max`` (the field table's flags)."""

from __future__ import annotations

import numpy as np
import pytest

from hol2lfd_qt.app import nrsh13
from hol2lfd_qt.app.parse import preset_from_dict, recipe_from_dict
from hol2lfd_qt.app.pipeline import run_recipe
from hol2lfd_qt.app.recipe import Recipe
from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import ParameterError, PresetError
from hol2lfd_qt.hologram import Hologram
from hol2lfd_qt.io.exr import write_pair
from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config
from hol2lfd_qt.io.png import read_png
from hol2lfd_qt.optics.params import SweepParams
from hol2lfd_qt.progress import drive

WLEN = (632.8e-9, 532e-9, 460e-9)


def _wut():
    rng = np.random.default_rng(5)
    f = rng.random((32, 40, 3)) * 255
    holo = Hologram(f, (3.45e-6, 3.45e-6), WLEN, kind="real", family="wut_disp", name="doll")
    cfg = NRSHConfig(
        wlen=WLEN,
        pixel_pitch=(3.45e-6,),
        method="fourier-fresnel",
        ref_wave_rad=1.06,
        bit_depth=8,
        extra={"dc_filter_type": "wut", "dc_filter_size": (0.15,), "img_flt": "L"},
        name="doll",
    )
    return holo, cfg


def _one_view(**kw):
    return SweepParams(
        distance_m=0.5, h_range_deg=(0.0, 0.0), v_range_deg=(0.0, 0.0), cols=1, rows=1,
        aperture_deg=0.0, **kw,
    )  # fmt: skip


def test_a_sweep_of_a_wut_hologram_runs_the_reference_steps_and_says_why(tmp_path):
    holo, cfg = _wut()
    recipe = Recipe(name="doll", config=cfg, sweep=_one_view())
    assert recipe.sweep.engine == "fast"  # what auto resolved to
    events = []
    drive(
        run_recipe(recipe, hologram=holo, out_dir=tmp_path, write_views=True, write_quilt=False),
        events.append,
    )
    notes = [e.message for e in events if e.stage == "load" and e.message.startswith("engine:")]
    assert len(notes) == 1 and "DC filter" in notes[0]
    want, _ = nrsh13.render_one(holo, cfg, distance_m=0.5, options=nrsh13.RunOptions())
    (png,) = sorted((tmp_path / "views").glob("*.png"))
    got = read_png(png)
    assert got.shape == want.shape and np.array_equal(got, want)


def test_fast_on_a_reference_only_step_is_one_error():
    holo, cfg = _wut()
    recipe = Recipe(name="doll", config=cfg, sweep=_one_view())
    with pytest.raises(ParameterError, match="fast engine does not run this") as info:
        drive(run_recipe(recipe, hologram=holo, write_quilt=False, engine="fast"))
    assert info.value.field == "engine"


def test_absolute_clip_levels_of_the_nrsh_table_reach_the_sweep():
    rng = np.random.default_rng(3)
    f = (rng.standard_normal((64, 64, 1)) + 1j * rng.standard_normal((64, 64, 1))).astype(
        np.complex64
    )
    holo = Hologram(f, (1e-6, 1e-6), (532e-9,), name="rnd")
    cfg = NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,), bit_depth=16)
    base = Recipe(name="rnd", config=cfg, sweep=_one_view())
    levels = drive(run_recipe(base, hologram=holo, write_quilt=False)).sweep.clip
    clipped = base.replace(nrsh={"clip_min": 0.0, "clip_max": 1.5})
    got = drive(run_recipe(clipped, hologram=holo, write_quilt=False)).sweep.clip
    assert tuple(got) == (0.0, 1.5) and tuple(levels) != (0.0, 1.5)
    assert clipped.key() != base.key() and "nrsh" not in base.parameters()


def _job(nrsh, tmp_path):
    cfg = tmp_path / "c.txt"
    save_config(NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,)), cfg)
    return {
        "name": "j",
        "real": "r.exr",
        "imag": "i.exr",
        "config": str(cfg),
        "sweep": {"distance_m": 0.01},
        "nrsh": nrsh,
    }


def test_job_tables_carry_the_nrsh_table_checked_by_field(tmp_path):
    r = recipe_from_dict(
        _job({"clip_min": 0.1, "clip_max": 2, "resize_fun": "dr"}, tmp_path),
        path=tmp_path / "jobs.toml",
    )
    assert r.nrsh == {"clip_min": 0.1, "clip_max": 2.0, "resize_fun": "DR"}
    with pytest.raises(PresetError, match=r"field 'job\[1\]\.nrsh\.clip_max'"):
        recipe_from_dict(
            _job({"clip_max": "x"}, tmp_path), path=tmp_path / "jobs.toml", where="job[1]"
        )
    with pytest.raises(PresetError, match=r"field 'nrsh\.cues'"):
        recipe_from_dict(_job({"cues": 1}, tmp_path), path=tmp_path / "jobs.toml")
    with pytest.raises(PresetError, match=r"field 'nrsh'"):
        recipe_from_dict(_job("DR", tmp_path), path=tmp_path / "jobs.toml")


def test_a_preset_keeps_its_nrsh_table_and_a_recipe_over_it_inherits_it(tmp_path):
    data = {
        "format": 1,
        "name": "p",
        "dataset": {"name": "p", "real": "r.exr", "imag": "i.exr"},
        "config": str(tmp_path / "c.txt"),
        "sweep": {"distance_m": 0.01},
        "nrsh": {"usagemode": "individual"},
    }
    save_config(NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,)), tmp_path / "c.txt")
    p = preset_from_dict(data, path=tmp_path / "p.toml")
    assert p.nrsh == {"usagemode": "individual"}
    (tmp_path / "p.toml").write_text(
        'format = 1\nname = "p"\nconfig = "c.txt"\n[dataset]\nname = "p"\nreal = "r.exr"\n'
        'imag = "i.exr"\n[sweep]\ndistance_m = 0.01\n[nrsh]\nusagemode = "individual"\n'
    )
    job = recipe_from_dict(
        {"preset": str(tmp_path / "p.toml"), "nrsh": {"fps": 5}}, path=tmp_path / "j.toml"
    )
    assert job.nrsh == {"usagemode": "individual", "fps": 5}


@pytest.fixture
def pair(tmp_path):
    rng = np.random.default_rng(11)
    f = (rng.standard_normal((64, 64, 1)) + 1j * rng.standard_normal((64, 64, 1))).astype(
        np.complex64
    )
    holo = Hologram(f, (1e-6, 1e-6), (532e-9,), name="rnd")
    real, imag = write_pair(holo, tmp_path, name="rnd")
    cfg = tmp_path / "rnd_000.txt"
    save_config(NRSHConfig(wlen=(532e-9,), pixel_pitch=(1e-6,), bit_depth=16), cfg)
    return ["--real", str(real), "--imag", str(imag), "--config", str(cfg)]


def test_sweep_takes_the_nrsh13_flags(pair, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["sweep", *pair, "--distance", "0.001", "--cols", "2", "--rows", "1",
            "--aperture", "1", "--h-range", "-0.2", "0.2", "-o", str(out)]  # fmt: skip
    assert main([*args, "--clip-min", "0", "--clip-max", "0.5"]) == 0
    import json

    vj = json.loads((out / "views.json").read_text())
    assert vj["clip"] == [0.0, 0.5]
    capsys.readouterr()
    rc = main([*args, "--overwrite", "--resize-fun", "DR", "--target-res", "16", "16"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "resize_fun" in err[0] and "Traceback" not in err[0]
    rc = main([*args, "--overwrite", "--clip-min", "0"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err == [
        "hol2lfd sweep: error: --clip-min: give --clip-min and --clip-max together"
    ]
