"""Presets of the 31 JPEG Pleno CTC holograms: each one's family, file and NRSH config as
the CTC states (data/ctc), ``presets check`` on a synthesized download in the family's
own layout (hdf5storage v7.3 / scipy v7 files with the family's variable names), and the
preset route from file to quilt for every family."""

from __future__ import annotations

import json
import tomllib

import hdf5storage
import numpy as np
import pytest
import scipy.io
import tomli_w

from hol2lfd_qt.app.presets import list_presets, load_preset
from hol2lfd_qt.cli import main
from hol2lfd_qt.ctc.holograms import list_holograms, load_hologram
from hol2lfd_qt.paths import presets_dir

CTC = list_holograms()
#: The CTC presets that read the database's own .mat file (the b<>com EXR-pair presets
#: keep their pair).
MAT_PRESETS = [n for n in CTC if load_preset(n).dataset.file]


def test_every_ctc_hologram_has_a_preset_with_its_family():
    names = {p.stem for p in list_presets()}
    assert set(CTC) <= names and len(CTC) == 31
    for n in CTC:
        pr, h = load_preset(n), load_hologram(n)
        assert pr.dataset.family == h.family, n
        if not pr.dataset.file:
            continue  # a b<>com EXR-pair preset (its config is NRSH 13's, docs/batch.md)
        assert pr.dataset.file == h.mat_file
        c, want = pr.config, h.config
        assert c.wlen == pytest.approx(want.wlen) and c.pixel_pitch == pytest.approx(
            want.pixel_pitch
        )
        assert (c.method, c.zero_pad, c.apod, c.perc_clip, c.bit_depth) == (
            want.method,
            want.zero_pad,
            want.apod,
            want.perc_clip,
            want.bit_depth,
        )
        assert c.ref_wave_rad == want.ref_wave_rad
        assert pr.sweep.distance_m in h.objective.rec_dists_m


def _variable(pr) -> str:
    if pr.dataset.variable:
        return pr.dataset.variable
    fam = pr.dataset.family
    if fam == "interfere4":
        return "dh" if pr.dataset.file.startswith("opt_") else "cghF"
    return {"interfere": "Hol", "emergimg": "u1", "bcom32": "data"}.get(fam, "dh")


def _write_download(pr, folder, size=(24, 32)) -> np.ndarray:
    """A small file named and laid out as the preset's download: the variable (a struct
    field for CGH.Hol), complex except WUT's real ``dh``; v7.3 by hdf5storage for the
    16K/interfere sets, v7 by scipy for the others."""
    nch = pr.dataset.channels
    shape = (*size, nch) if nch > 1 else size
    rng = np.random.default_rng(len(pr.name))
    field = rng.normal(size=shape) + 1j * rng.normal(size=shape)
    if pr.dataset.family.startswith("wut"):
        field = np.abs(field) * 100.0
    var = _variable(pr)
    data = {"CGH": {"Hol": field}} if var == "CGH.Hol" else {var: field}
    path = folder / pr.dataset.file
    if pr.dataset.family.startswith("interfere") or "16K" in pr.dataset.file:
        hdf5storage.savemat(str(path), data, format="7.3", matlab_compatible=True)
    else:
        scipy.io.savemat(path, data, do_compression=True)
    return field


@pytest.mark.parametrize("name", MAT_PRESETS)
def test_presets_check_verifies_a_download(name, tmp_path, capsys):
    pr = load_preset(name)
    _write_download(pr, tmp_path)
    code = main(["presets", "check", name, "--data-dir", str(tmp_path), "--json"])
    doc = json.loads(capsys.readouterr().out)
    checks = {c["item"]: c["ok"] for c in doc["checks"]}
    assert checks["file.exists"] and checks["file.opens"] and checks["file.family"]
    assert checks["file.channels"] is True
    # the synthesized file is small: the sizes the preset knows are reported as differing
    known = [k for k in ("file.width", "file.height") if checks[k] is not None]
    assert all(checks[k] is False for k in known) and code == (1 if known else 0)
    # the same preset with the small file's sizes: everything it knows matches
    raw = tomllib.loads((presets_dir() / f"{name}.toml").read_text())
    raw["dataset"].update(width=32, height=24)
    raw["config"]["file"] = str((presets_dir() / raw["config"]["file"]).resolve())
    small = tmp_path / f"{name}_small.toml"
    small.write_text(tomli_w.dumps(raw))
    assert main(["presets", "check", str(small), "--data-dir", str(tmp_path)]) == 0
    capsys.readouterr()
    (tmp_path / pr.dataset.file).unlink()
    assert main(["presets", "check", str(small), "--data-dir", str(tmp_path)]) == 1
    assert "not found" in capsys.readouterr().out


#: One preset per family (and the WUT real-valued on-axis hologram, the 1-of-3 channel
#: Piano16KR), at a distance that fits the small synthesized file.
ROUTE = ["deepchess", "cornellbox3_16k", "astronaut", "warsaw_mermaid", "dice8k4k", "piano16kr"]


@pytest.mark.parametrize("name", ROUTE)
def test_sweep_preset_with_a_download_writes_the_quilt(name, tmp_path, capsys):
    pr = load_preset(name)
    _write_download(pr, tmp_path, size=(48, 64))
    out = tmp_path / "out"
    argv = ["sweep", "--preset", name, "--data-dir", str(tmp_path), "--quilt", "-o", str(out)]
    import math

    # a distance at which the widest view's window stays inside the 48 x 64 file
    a = math.radians(pr.sweep.h_range_deg[1] + pr.sweep.aperture_deg)
    z = 0.3 * 48 * pr.config.pixel_pitch[0] / math.tan(a)
    code = main([*argv, "--distance", f"{math.copysign(z, pr.sweep.distance_m):.6g}"])
    assert code == 0, capsys.readouterr().err
    quilts = list(out.glob(f"{name}_qs8x6a*.png"))
    assert len(quilts) == 1 and len(list(out.glob("*.png"))) == 49
    doc = json.loads((out / "views.json").read_text())
    assert doc["hologram"]["height"] == 48 and doc["hologram"]["width"] == 64
