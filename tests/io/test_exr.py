"""EXR pair I/O: bit-exact round trips and one clear error per bad-input case."""

from __future__ import annotations

import numpy as np
import OpenEXR
import pytest

from hol2lfd_qt import Hologram
from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io.exr import check_pair, find_pairs, read_exr_info, read_pair, write_pair


def _random_holo(shape=(48, 64), channels=3, dtype=np.float32, seed=1):
    rng = np.random.default_rng(seed)
    re = rng.normal(size=(*shape, channels)).astype(dtype).astype(np.float32)
    im = rng.normal(size=(*shape, channels)).astype(dtype).astype(np.float32)
    wl = (640e-9, 532e-9, 473e-9)[:channels] if channels <= 3 else tuple([5e-7] * channels)
    return Hologram(
        field=(re + 1j * im).astype(np.complex64), pitch=0.4e-6, wavelengths=wl, name="rt"
    )


def _write_exr(path, channels: dict):
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(hdr, channels).write(str(path))


@pytest.mark.parametrize("half", [False, True])
def test_pair_round_trips_bit_exactly(tmp_path, half):
    holo = _random_holo(dtype=np.float16 if half else np.float32)
    real, imag = write_pair(holo, tmp_path, half=half)
    assert real.name == "rt_real.exr" and imag.name == "rt_imag.exr"
    back = read_pair(real, imag, pitch=0.4e-6)
    assert back.field.dtype == np.complex64
    assert back.field.shape == holo.field.shape
    # Bit-exact: compare the raw bytes of the float32 parts.
    np.testing.assert_array_equal(back.field.view(np.uint32), holo.field.view(np.uint32))
    assert back.name == "rt"
    assert back.wavelengths == holo.wavelengths
    assert back.source == (real, imag)


def test_half_file_holds_half_values(tmp_path):
    holo = _random_holo()
    real, _ = write_pair(holo, tmp_path, half=True)
    f = OpenEXR.File(str(real), separate_channels=True)
    assert f.channels()["R"].pixels.dtype == np.float16


def test_channels_are_in_wavelength_order(tmp_path):
    # Each channel holds a distinct constant: R=1, G=2, B=3 must land at index 0, 1, 2.
    ones = np.ones((8, 8), np.float32)
    _write_exr(tmp_path / "c_real.exr", {"B": 3 * ones, "R": 1 * ones, "G": 2 * ones})
    _write_exr(tmp_path / "c_imag.exr", {"B": -3 * ones, "R": -1 * ones, "G": -2 * ones})
    h = read_pair(tmp_path / "c_real.exr", tmp_path / "c_imag.exr")
    assert h.field[0, 0].tolist() == [1 - 1j, 2 - 2j, 3 - 3j]


def test_single_channel_files(tmp_path):
    holo = _random_holo(channels=1)
    real, imag = write_pair(holo, tmp_path)
    back = read_pair(real, imag)
    assert back.channels == 1
    np.testing.assert_array_equal(back.field, holo.field)


def test_missing_file_is_named(tmp_path):
    real, _ = write_pair(_random_holo(), tmp_path)
    missing = tmp_path / "nope_imag.exr"
    with pytest.raises(HologramFileError, match="nope_imag.exr: file not found"):
        read_pair(real, missing)


def test_not_an_exr_is_named(tmp_path):
    real, _ = write_pair(_random_holo(), tmp_path)
    bad = tmp_path / "bad_imag.exr"
    bad.write_bytes(b"this is not an EXR file at all")
    with pytest.raises(HologramFileError, match="bad_imag.exr: not an OpenEXR file"):
        read_pair(real, bad)


def test_truncated_exr_is_an_error_naming_the_file(tmp_path):
    real, imag = write_pair(_random_holo(shape=(64, 64)), tmp_path)
    data = imag.read_bytes()
    imag.write_bytes(data[: len(data) // 2])
    with pytest.raises(HologramFileError, match="rt_imag.exr"):
        read_pair(real, imag)


def test_size_mismatch_names_both_files_and_sizes(tmp_path):
    a = _random_holo(shape=(32, 32))
    b = _random_holo(shape=(32, 48))
    real, _ = write_pair(a, tmp_path / "a")
    _, imag = write_pair(b, tmp_path / "b")
    with pytest.raises(HologramFileError) as err:
        read_pair(real, imag)
    msg = str(err.value)
    assert "differ in size" in msg and "32x32" in msg and "48x32" in msg
    assert str(real) in msg and str(imag) in msg
    assert err.value.paths == (real, imag)


def test_channel_set_mismatch_names_the_channels(tmp_path):
    z = np.zeros((8, 8), np.float32)
    _write_exr(tmp_path / "m_real.exr", {"R": z, "G": z, "B": z})
    _write_exr(tmp_path / "m_imag.exr", {"R": z, "G": z})
    with pytest.raises(HologramFileError, match="different channels.*B,G,R|different channels"):
        read_pair(tmp_path / "m_real.exr", tmp_path / "m_imag.exr")


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_values_are_located(tmp_path, bad):
    holo = _random_holo(shape=(16, 16))
    real, imag = write_pair(holo, tmp_path)
    re = holo.field.real.copy()
    re[5, 7, 1] = bad
    _write_exr(real, {n: np.ascontiguousarray(re[:, :, i]) for i, n in enumerate("RGB")})
    with pytest.raises(
        HologramFileError, match=r"rt_real.exr: channel G .*non-finite.*row 5, column 7"
    ):
        read_pair(real, imag)


def test_wavelength_count_must_match_channels(tmp_path):
    real, imag = write_pair(_random_holo(), tmp_path)
    with pytest.raises(HologramFileError, match="3 channel.*2 wavelength"):
        read_pair(real, imag, wavelengths=(6e-7, 5e-7))


def test_info_and_pair_scan(tmp_path):
    real, imag = write_pair(_random_holo(shape=(20, 30)), tmp_path)
    info = read_exr_info(real)
    assert (info.width, info.height, info.channels) == (30, 20, ("R", "G", "B"))
    assert check_pair(real, imag)[1].path == imag
    (tmp_path / "lonely_real.exr").write_bytes(b"")
    assert find_pairs(tmp_path) == [(real, imag)]


def test_write_is_atomic_on_failure(tmp_path, monkeypatch):
    holo = _random_holo()

    class Boom(Exception):
        pass

    def fail(*a, **k):
        raise Boom

    monkeypatch.setattr(OpenEXR.File, "write", fail)
    with pytest.raises(Boom):
        write_pair(holo, tmp_path)
    assert list(tmp_path.iterdir()) == []  # no partial or temporary file left behind


def _claim_size(path, width, height):
    """Rewrite the dataWindow of ``path``'s header to claim ``width`` x ``height``."""
    data = bytearray(path.read_bytes())
    key = b"dataWindow\0box2i\0"
    at = data.index(key) + len(key) + 4
    x0, y0 = np.frombuffer(bytes(data[at : at + 8]), "<i4")
    data[at + 8 : at + 16] = np.array([x0 + width - 1, y0 + height - 1], "<i4").tobytes()
    path.write_bytes(bytes(data))


def test_a_header_claiming_two_million_squared_is_refused_before_allocating(tmp_path, monkeypatch):
    real, imag = write_pair(_random_holo(shape=(16, 16)), tmp_path)
    for p in (real, imag):
        _claim_size(p, 2_000_000, 2_000_000)
    allocated = []
    real_empty = np.empty
    monkeypatch.setattr(
        np, "empty", lambda shape, *a, **k: allocated.append(shape) or real_empty(shape, *a, **k)
    )
    with pytest.raises(HologramFileError) as err:
        read_pair(real, imag)
    msg = str(err.value)
    assert str(real) in msg and "2000000x2000000" in msg and "GiB are available" in msg
    assert allocated == []


def test_memory_check_uses_what_is_available(tmp_path, monkeypatch):
    from hol2lfd_qt.io import exr

    real, imag = write_pair(_random_holo(shape=(64, 64)), tmp_path)
    need = 64 * 64 * 3 * 8 + exr.STRIPE_ROWS * 64 * 3 * 4
    monkeypatch.setattr(exr, "available_memory_bytes", lambda: need - 1)
    with pytest.raises(HologramFileError, match="needs 0.0 GiB"):
        read_pair(real, imag)
    monkeypatch.setattr(exr, "available_memory_bytes", lambda: need)
    assert read_pair(real, imag).shape == (64, 64)


def test_openexr_messages_go_into_the_one_error_line(tmp_path, capfd):
    real, imag = write_pair(_random_holo(shape=(256, 256)), tmp_path)
    data = imag.read_bytes()
    imag.write_bytes(data[: len(data) * 2 // 3])
    capfd.readouterr()
    with pytest.raises(HologramFileError) as err:
        read_pair(real, imag)
    out = capfd.readouterr()
    assert out.err == "" and out.out == ""  # nothing printed beside the error
    msg = str(err.value)
    assert msg.startswith(str(imag)) and "\n" not in msg
    assert "truncated" in msg or "EXR_ERR" in msg


@pytest.mark.parametrize("value", [1e30, -3e21])
def test_implausible_values_are_located(tmp_path, monkeypatch, value):
    from hol2lfd_qt.io import exr

    monkeypatch.setattr(exr, "STRIPE_ROWS", 4)  # the row is found in a later stripe
    holo = _random_holo(shape=(16, 16))
    real, imag = write_pair(holo, tmp_path)
    im = holo.field.imag.copy()
    im[9, 3, 2] = value
    _write_exr(imag, {n: np.ascontiguousarray(im[:, :, i]) for i, n in enumerate("RGB")})
    with pytest.raises(
        HologramFileError, match=r"rt_imag.exr: channel B has 1 value\(s\) beyond.*row 9, column 3"
    ):
        read_pair(real, imag)


def test_stripes_reassemble_the_field_exactly(tmp_path, monkeypatch):
    from hol2lfd_qt.io import exr

    monkeypatch.setattr(exr, "STRIPE_ROWS", 5)  # 48 rows: 9 full stripes and one of 3
    holo = _random_holo(shape=(48, 40), dtype=np.float16)
    real, imag = write_pair(holo, tmp_path, half=True)
    back = read_pair(real, imag)
    np.testing.assert_array_equal(back.field.view(np.uint32), holo.field.view(np.uint32))


def test_openexr_notes_are_kept_only_for_files_that_had_some(tmp_path, monkeypatch):
    from hol2lfd_qt.io import exr

    monkeypatch.setattr(exr, "_NOTES", {})
    for i in range(5):  # headers read for a file list: nothing said, nothing kept
        real, imag = write_pair(_random_holo((16, 16), seed=i), tmp_path / f"p{i}", name="h")
        check_pair(real, imag)
        read_exr_info(real)
    assert exr._NOTES == {}
    monkeypatch.setattr(exr, "_MAX_NOTED", 3)
    for i in range(6):  # a library that complains about every file: the oldest dropped
        path = tmp_path / f"n{i}.exr"

        def speak(path=path):  # as the C++ library does: straight to file descriptor 2
            import os

            os.write(2, f"{path}: a note\n".encode())

        exr._openexr_call(path, "reading", speak)
    assert list(exr._NOTES) == [tmp_path / f"n{i}.exr" for i in (3, 4, 5)]
