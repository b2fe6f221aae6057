"""``hol2lfd ctc compare`` fails before the work (every input's header, every output path),
writes what was rated when a later file fails, streams ``--save-views`` to disk (the same
files as ``ctc views`` writes), and rates binary holograms by the Hamming distance."""

from __future__ import annotations

import gc
import json
import weakref

import numpy as np
import pytest

from hol2lfd_qt.cli import main


@pytest.fixture(scope="module")
def two(tiny, tmp_path_factory):
    """Two decoded copies of the tiny hologram: 5- and 8-bit quantised."""
    _ctc, toml, npy = tiny
    folder = tmp_path_factory.mktemp("two")
    out = []
    for b in (5, 8):
        f = folder / f"tiny_{6 * b}bpp.npz"
        assert (
            main(["ctc", "quantise", str(npy), "-p", str(toml), "--bits", str(b), "-o", str(f)])
            == 0
        )
        out.append(f)
    return out


def _compare(tiny, files, *extra):
    _ctc, toml, npy = tiny
    return main(["ctc", "compare", str(npy), *map(str, files), "-p", str(toml), *map(str, extra)])


def _bad_last(tmp_path, tiny, kind: str):
    _ctc, _toml, npy = tiny
    field = np.load(npy)
    bad = tmp_path / f"bad_{kind}.npy"
    if kind == "channels":
        np.save(bad, field[:, :, :2])
    elif kind == "shape":
        np.save(bad, field[:64])
    elif kind == "real":
        np.save(bad, field.real)
    elif kind == "cut":
        np.save(bad, field)
        bad.write_bytes(bad.read_bytes()[:-100])
    elif kind == "object":
        np.save(bad, np.array([None, 1], dtype=object), allow_pickle=True)
    return bad


@pytest.mark.parametrize(
    ("kind", "msg"),
    [
        ("channels", "2 channel(s) but the cfg tiny_000 has 3 wavelength(s)"),
        ("shape", "64x128 differs from the original tiny.npy's 128x128"),
        ("real", "expected complex values, got float32"),
        ("object", "not a readable .npy file (holds Python objects, not numbers)"),
        ("cut", "cut short (393244 bytes, its header needs 393344)"),
    ],
)
def test_a_bad_last_file_is_refused_before_anything_is_rendered(
    kind, msg, tiny, two, tmp_path, capsys
):
    bad = _bad_last(tmp_path, tiny, kind)
    out = tmp_path / "m.csv"
    assert _compare(tiny, [*two, bad], "--csv", out) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and str(bad) in err and "\n" not in err and "Traceback" not in err, err
    assert not out.exists()  # nothing was computed, nothing written


@pytest.mark.parametrize(
    ("flag", "target", "msg"),
    [
        ("--json", "{file}/x.json", "--json: {file} is a file, so {file}/x.json cannot be written"),
        ("--csv", "{dir}", "--csv: {dir} is a folder, expected a file name"),
        ("--bd-csv", "{file}/a/b.csv", "--bd-csv: {file} is a file, so"),
        ("--plot", "{dir}", "--plot: {dir} is a folder"),
        ("--save-views", "{file}", "--save-views: {file} is a file, expected a folder"),
        ("--save-views", "{file}/sub", "--save-views: {file} is a file, so"),
    ],
)
def test_a_bad_output_path_is_refused_first_naming_the_flag(
    flag, target, msg, tiny, two, tmp_path, capsys
):
    a_file, a_dir = tmp_path / "f", tmp_path / "d"
    a_file.write_text("x")
    a_dir.mkdir()
    fill = {"file": a_file, "dir": a_dir}
    csv_out = tmp_path / "first.csv"
    assert _compare(tiny, two, "--csv", csv_out, flag, target.format(**fill)) == 2
    err = capsys.readouterr().err.strip()
    assert msg.format(**fill) in err and "\n" not in err, err
    assert not csv_out.exists() or flag == "--csv"


def test_one_file_for_two_flags_is_refused(tiny, two, tmp_path, capsys):
    same = tmp_path / "same.txt"
    assert _compare(tiny, two, "--csv", same, "--json", same) == 2
    err = capsys.readouterr().err
    assert f"--csv: {same} is also given to --json" in err and not same.exists()


def test_a_later_file_that_fails_leaves_what_was_rated(tiny, two, tmp_path, capsys):
    _ctc, _toml, npy = tiny
    nan = tmp_path / "tiny_nan_60bpp.npy"
    field = np.load(npy)
    field[3, 4, 1] = np.nan  # a header like any other: found only when read
    np.save(nan, field)
    out, csv_out = tmp_path / "m.json", tmp_path / "m.csv"
    assert _compare(tiny, [*two, nan], "--json", out, "--csv", csv_out) == 2
    err = capsys.readouterr().err.strip()
    assert f"{nan}: " in err and "non-finite values (NaN" in err and "\n" not in err
    assert "the 2 decoded file(s) rated before it are written (--csv, --json)" in err
    doc = json.loads(out.read_text())
    assert [d["label"] for d in doc["decoded"]] == [t.name for t in two]
    assert len(csv_out.read_text().splitlines()) == 1 + 2 * 3 * (12 + 1)


def test_save_views_streams_the_files_ctc_views_writes(tiny, two, tmp_path):
    ctc, toml, npy = tiny
    sv = tmp_path / "sv"
    assert _compare(tiny, two, "--save-views", sv) == 0
    # the original's views: byte for byte what `ctc views` writes
    assert main(["ctc", "views", str(toml), "--file", str(npy), "-o", str(tmp_path / "v")]) == 0
    ref = tmp_path / "v" / "tiny_000"
    got = sv / "GT" / "tiny_000"
    names = sorted(p.name for p in ref.iterdir())
    assert names == sorted(p.name for p in got.iterdir()) and len(names) == 13
    for n in names:
        assert (got / n).read_bytes() == (ref / n).read_bytes(), n
    # a decoded file's views: what `ctc views --clip-from` the original's limits writes
    d = tmp_path / "d"
    argv = ["ctc", "views", str(toml), "--file", str(two[0]), "-o", str(d), "--clip-from", str(ref)]
    assert main(argv) == 0
    mine = sv / two[0].stem / "tiny_000"
    for p in sorted((d / "tiny_000").glob("*.png")):
        assert (mine / p.name).read_bytes() == p.read_bytes(), p.name
    doc = json.loads((mine / "ctc_views.json").read_text())
    assert doc["source"] == two[0].name and len(doc["views"]) == 12


def test_decoded_views_are_not_held_while_streaming(tiny, two):
    """With a sink, each decoded view is released once rated and written: at most the
    one being rated is alive (weak references to every image the sink was given)."""
    from hol2lfd_qt.ctc.compare import Decoded, compare
    from hol2lfd_qt.ctc.files import load_field
    from hol2lfd_qt.progress import drive

    ctc, _toml, npy = tiny
    original = load_field(npy, ctc.config)
    items = [Decoded(p.name, lambda p=p: load_field(p, ctc.config), None, "d") for p in two]
    alive_max = []
    refs: list = []

    def sink(label, rv):
        gc.collect()
        if label is not None:
            alive_max.append(sum(r() is not None for r in refs))
            refs.append(weakref.ref(rv.image))

    res = drive(compare(original, items, ctc.config, ctc.objective_views(), sink=sink))
    assert len(refs) == 24 and max(alive_max) <= 1
    assert all(d.render is None for d in res.decoded) and res.original is None
    kept = drive(compare(original, items[:1], ctc.config, ctc.objective_views(), keep_images=True))
    assert len(kept.decoded[0].render.views) == 12  # the GUI's display keeps them


def test_binary_holograms_are_rated_by_the_hamming_distance(tiny, tmp_path, capsys):
    _ctc, toml, npy = tiny
    field = np.load(npy)
    binary = np.where(field.real >= 0, 1, -1).astype(np.complex64)
    flipped = binary.copy()
    flipped[:5, :7, 0] *= -1  # 35 samples of red
    flipped[10, :3, 2] *= -1  # 3 of blue
    a, b = tmp_path / "bin.npy", tmp_path / "bin_flip.npy"
    np.save(a, binary)
    np.save(b, flipped)
    out, csv_out = tmp_path / "h.json", tmp_path / "h.csv"
    argv = ["ctc", "compare", str(a), str(b), "-p", str(toml), "--json", str(out),
            "--csv", str(csv_out)]  # fmt: skip
    assert main(argv) == 0
    hol = json.loads(out.read_text())["decoded"][0]["hologram"]
    assert hol["hamming_hol"] == [35, 0, 3]
    assert hol["ssim_hol"] == [None] * 3 and hol["ussim_hol"] == [None] * 3  # NaN: not computed
    assert "Hamming 35" in capsys.readouterr().out
    import csv

    rows = list(csv.DictReader(csv_out.open()))
    assert {r["hamming_hol"] for r in rows if r["colour"] == "R"} == {"35"}


def test_the_compare_page_route_checks_every_header_before_rendering(tiny, two, tmp_path):
    from hol2lfd_qt.ctc.compare import compare_files
    from hol2lfd_qt.errors import HologramFileError

    ctc, _toml, npy = tiny
    bad = _bad_last(tmp_path, tiny, "channels")
    gen = compare_files(ctc, npy, [(two[0], 30.0, "q"), (bad, 48.0, "q")])
    stages = []
    with pytest.raises(HologramFileError, match="2 channel") as info:
        for ev in gen:
            stages.append(ev.stage)
    assert stages == [] and str(bad) in str(info.value)


def test_save_views_refuses_two_files_that_would_share_a_folder(tiny, two, tmp_path, capsys):
    other = tmp_path / "elsewhere"
    other.mkdir()
    twin = other / two[0].name
    twin.write_bytes(two[0].read_bytes())
    sv = tmp_path / "sv"
    assert _compare(tiny, [two[0], twin], "--save-views", sv, "--codec", "a", "b") == 2
    err = capsys.readouterr().err.strip()
    assert f"--save-views: {twin} and {two[0]} would share the folder" in err, err
    assert not sv.exists()
