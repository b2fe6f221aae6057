"""The views and quilt of a .mat (v5 and v7.3) or .npy hologram are byte-identical to those
of the EXR pair holding the same field (through the recipe pipeline: sweep, views, quilt)."""

from __future__ import annotations

import hdf5storage
import numpy as np
import pytest
import scipy.io
from tests.points_preset import write_points_preset

from hol2lfd_qt.app.pipeline import load_hologram, run_recipe
from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.io.source import open_source
from hol2lfd_qt.progress import drive


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}  # fmt: skip


@pytest.mark.parametrize("fmt", ["mat73", "mat5", "npy"])
def test_views_of_a_mat_or_npy_file_equal_those_of_the_exr_pair(tmp_path, fmt):
    preset = write_points_preset(tmp_path, tmp_path / "data")
    recipe = load_preset(preset).with_files(tmp_path / "data")
    exr = load_hologram(recipe)
    drive(run_recipe(recipe, hologram=exr, out_dir=tmp_path / "exr", write_views=True))

    field = exr.field.astype(np.complex128)  # as MATLAB holds it (double)
    if fmt == "mat73":
        path = tmp_path / "pts.mat"
        hdf5storage.savemat(
            str(path), {"CGH": {"Hol": field}}, format="7.3", matlab_compatible=True
        )
    elif fmt == "mat5":
        path = tmp_path / "pts.mat"
        scipy.io.savemat(path, {"Hol": field}, do_compression=True)
    else:
        path = tmp_path / "pts.npy"
        np.save(path, exr.field)
    holo = open_source(path).load(recipe.config, name=exr.name)
    assert np.array_equal(holo.field, exr.field)
    drive(run_recipe(recipe, hologram=holo, out_dir=tmp_path / "other", write_views=True))
    a, b = _files(tmp_path / "exr"), _files(tmp_path / "other")
    assert len(a) > 2 and a.keys() == b.keys()
    views = [k for k in a if k.endswith(".png")]
    assert len(views) >= 3
    for k in a:
        if k.endswith(".png"):
            assert a[k] == b[k], k
