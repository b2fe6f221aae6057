"""MATLAB .mat reading (io.mat) on files written by independent writers: hdf5storage in
MATLAB-compatible mode for v7.3, scipy.io.savemat for v5/v6/v7; h5py by hand for the
layouts MATLAB writes that hdf5storage does not (chunked datasets, lying headers)."""

from __future__ import annotations

import h5py
import hdf5storage
import numpy as np
import pytest
import scipy.io

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io import mat


def _field(shape, dtype=np.complex128, seed=0):
    rng = np.random.default_rng(seed)
    f = rng.normal(size=shape) + 1j * rng.normal(size=shape)
    return f.astype(dtype)


def _save73(path, data):
    hdf5storage.savemat(str(path), data, format="7.3", matlab_compatible=True)


@pytest.mark.parametrize("dtype", [np.complex128, np.complex64])
@pytest.mark.parametrize("shape", [(6, 5), (6, 5, 3)])
def test_v73_complex_round_trip_in_numpy_order(tmp_path, dtype, shape):
    f = _field(shape, dtype)
    p = tmp_path / "u.mat"
    _save73(p, {"u1": f})
    assert mat.mat_version(p) == "7.3"
    # MATLAB's column-major layout: HDF5 holds the transpose, complex as {real, imag}
    with h5py.File(p) as fh:
        assert fh["u1"].shape == tuple(reversed(shape))
        assert fh["u1"].dtype.names == ("real", "imag")
    got = mat.read_variable(p, "u1")
    assert got.dtype == np.complex64 and got.shape == shape
    assert np.array_equal(got, f.astype(np.complex64))
    assert got[1, 2, ...].tolist() == f[1, 2, ...].astype(np.complex64).tolist()


def test_v73_struct_fields_logical_and_real(tmp_path):
    hol = _field((4, 7))
    hbin = _field((4, 8)).real > 0
    p = tmp_path / "cgh.mat"
    _save73(
        p,
        {
            "CGH": {"Hol": hol, "setup": {"pp": np.array([2e-6, 2e-6]), "wlen": np.array(633e-9)}},
            "Hbin": hbin,
            "dh": np.arange(12.0).reshape(3, 4),
        },
    )
    names = {v.name: v for v in mat.list_variables(p)}
    assert set(names) == {"CGH.Hol", "CGH.setup.pp", "CGH.setup.wlen", "Hbin", "dh"}
    assert names["Hbin"].kind == "binary" and names["CGH.Hol"].kind == "complex"
    assert names["dh"].kind == "real" and names["CGH.Hol"].shape == (4, 7)
    b = mat.read_variable(p, "Hbin")
    assert b.dtype == np.bool_ and np.array_equal(b, hbin)
    assert np.array_equal(mat.read_variable(p, "CGH.Hol"), hol.astype(np.complex64))
    assert np.array_equal(mat.read_variable(p, "dh"), np.arange(12.0).reshape(3, 4))
    assert mat.read_numbers(p, "CGH.setup.pp") == (2e-6, 2e-6)
    assert mat.read_numbers(p, "CGH.setup.wlen") == (633e-9,)


@pytest.mark.parametrize("threads", [1, 4])
def test_v73_chunked_read_in_many_slabs(tmp_path, monkeypatch, threads):
    """A chunked dataset (as MATLAB writes large ones) read in slabs smaller than the
    array, by several threads: the same values as reading it whole."""
    f = _field((40, 33, 3), np.complex64, seed=2)
    p = tmp_path / "chunked.mat"
    _save73(p, {"H": f[:1, :1]})  # the MATLAB header and userblock
    with h5py.File(p, "a") as fh:
        del fh["H"]
        ds = fh.create_dataset(
            "H",
            data=_compound(f),
            chunks=(1, 5, 40),
            compression="gzip",
        )
        ds.attrs["MATLAB_class"] = np.bytes_(b"single")
    monkeypatch.setattr(mat, "SLAB_BYTES", 5 * 40 * 8)
    got = mat.read_variable(p, "H", threads=threads)
    assert np.array_equal(got, f)


def _compound(f):
    t = f.transpose(2, 1, 0)
    out = np.empty(t.shape, dtype=[("real", "<f4"), ("imag", "<f4")])
    out["real"], out["imag"] = t.real, t.imag
    return out


@pytest.mark.parametrize("fmt,compress", [("5", False), ("5", True)])
def test_v5_v6_v7_complex_struct_logical(tmp_path, fmt, compress):
    """scipy writes v5 (uncompressed: v6; compressed: v7)."""
    f = _field((5, 6, 3))
    hbin = f.real[:, :, 0] > 0
    p = tmp_path / "h.mat"
    scipy.io.savemat(
        p,
        {"H": f, "Hbin": hbin, "CGH": {"Hol": f[:, :, 0], "setup": {"pp": 3.45e-6}}},
        format=fmt,
        do_compression=compress,
    )
    assert mat.mat_version(p) == "5"
    names = {v.name: v for v in mat.list_variables(p)}
    assert names["H"].kind == "complex" and names["H"].shape == (5, 6, 3)
    assert names["Hbin"].kind == "binary" and names["CGH.Hol"].kind == "complex"
    assert np.array_equal(mat.read_variable(p, "H"), f.astype(np.complex64))
    b = mat.read_variable(p, "Hbin")
    assert b.dtype == np.bool_ and np.array_equal(b, hbin)
    assert np.array_equal(mat.read_variable(p, "CGH.Hol"), f[:, :, 0].astype(np.complex64))
    assert mat.read_numbers(p, "CGH.setup.pp") == (3.45e-6,)


def test_missing_variable_names_the_file_and_what_it_has(tmp_path):
    p = tmp_path / "x.mat"
    _save73(p, {"u1": _field((3, 3))})
    with pytest.raises(HologramFileError, match=r"x\.mat: no array variable 'Hol' \(has u1\)"):
        mat.read_variable(p, "Hol")


def test_truncated_v73_file_is_one_line_naming_it(tmp_path):
    p = tmp_path / "cut.mat"
    _save73(p, {"u1": _field((64, 64, 3))})
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(HologramFileError) as exc:
        mat.read_variable(p, "u1")
    msg = str(exc.value)
    assert str(p) in msg and "\n" not in msg and exc.value.paths == (p,)


def test_lying_v73_header_is_refused_before_allocating(tmp_path):
    """A dataset claiming 3 x 10^6 x 10^6 complex values (chunked, nothing stored)."""
    p = tmp_path / "lie.mat"
    _save73(p, {"dummy": np.zeros((2, 2))})
    with h5py.File(p, "a") as fh:
        ds = fh.create_dataset(
            "H",
            shape=(3, 10**6, 10**6),
            chunks=(1, 64, 64),
            dtype=[("real", "<f8"), ("imag", "<f8")],
        )
        ds.attrs["MATLAB_class"] = np.bytes_(b"double")
    with pytest.raises(HologramFileError, match=r"lie\.mat: H claims 1000000x1000000x3 .* GiB"):
        mat.read_variable(p, "H")


def test_not_a_mat_file(tmp_path):
    p = tmp_path / "junk.mat"
    p.write_bytes(b"hello world" * 20)
    with pytest.raises(HologramFileError, match="junk.mat: not a MATLAB v5/v7/v7.3 file"):
        mat.list_variables(p)


def test_non_finite_values_are_refused(tmp_path):
    f = _field((4, 4))
    f[2, 1] = np.nan
    p = tmp_path / "nan.mat"
    _save73(p, {"Hol": f})
    with pytest.raises(HologramFileError, match="nan.mat: Hol has non-finite"):
        mat.read_variable(p, "Hol")


def test_damaged_v5_data_type_is_refused_not_a_crash(tmp_path):
    """scipy's reader segfaults on an unknown data-type code in an array's data tag (found
    by fuzzing); the structural check refuses the file first."""
    p = tmp_path / "bad.mat"
    scipy.io.savemat(p, {"pp": 2e-6})
    data = bytearray(p.read_bytes())
    # element at 128: tag (8), flags (16), dims (16), small name (8), then the data tag
    assert data[128 + 8 + 40 : 128 + 8 + 44] == (9).to_bytes(4, "little")
    data[128 + 8 + 40] = 231
    p.write_bytes(bytes(data))
    with pytest.raises(HologramFileError, match="bad.mat: damaged MATLAB v5/v7 file: unknown data"):
        mat.list_variables(p)


def test_ctc_load_field_reads_v73(tmp_path):
    """ctc's hologram files take MATLAB v7.3 (the 16K CTC holograms can only be v7.3)."""
    from hol2lfd_qt.ctc.files import load_field
    from hol2lfd_qt.io.nrsh_config import NRSHConfig

    f = _field((8, 6, 3))
    p = tmp_path / "DeepChess.mat"
    _save73(p, {"cghF": f[:, :, 0], "pp": np.array(3.45e-6), "wlen": np.array(532e-9)})
    cfg = NRSHConfig(wlen=(532e-9,), pixel_pitch=(3.45e-6, 3.45e-6), name="deepchess2_000")
    holo = load_field(p, cfg)
    assert holo.channels == 1 and np.array_equal(
        holo.field[:, :, 0], f[:, :, 0].astype(np.complex64)
    )
    p = tmp_path / "two.mat"
    _save73(p, {"a": f, "b": f})
    with pytest.raises(HologramFileError, match="2 candidate arrays .*--variable"):
        load_field(p, cfg)
    assert np.array_equal(
        load_field(p, cfg, variable="b").field[:, :, 0], f[:, :, 0].astype(np.complex64)
    )
