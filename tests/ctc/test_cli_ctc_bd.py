"""``hol2lfd ctc compare``: BD-rate beside BD-PSNR, the CTC's per-view BD table, each
colour's own rates, the CTC's cubic fit said in the output, refused deltas with their
reason — checked against an independent Bjontegaard computation and closed forms."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from hol2lfd_qt.cli import main

from . import bjontegaard_independent as indep

BITS = (3, 4, 5, 8)


@pytest.fixture(scope="module")
def series(tiny, tmp_path_factory):
    """The tiny hologram quantised at 4 bit depths with the hybrid and no-clip clip
    points: {method: [files]}."""
    _ctc, toml, npy = tiny
    folder = tmp_path_factory.mktemp("series")
    out = {}
    for method in ("hybrid", "noclip"):
        out[method] = []
        for b in BITS:
            f = folder / f"tiny_{method}_{2 * 3 * b}bpp.npz"
            argv = ["ctc", "quantise", str(npy), "-p", str(toml), "--bits", str(b),
                    "--method", method, "-o", str(f)]  # fmt: skip
            assert main(argv) == 0
            out[method].append(f)
    return out


def _run(tiny, files, tmp_path, *extra, name="r"):
    _ctc, toml, npy = tiny
    out = tmp_path / f"{name}.json"
    argv = ["ctc", "compare", str(npy), *map(str, files), "-p", str(toml), "--json", str(out),
            *map(str, extra)]  # fmt: skip
    assert main(argv) == 0
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def two_codecs(tiny, series, tmp_path_factory):
    """One compare run of both series (hybrid first: the anchor), JSON, BD CSV, stdout."""
    tmp = tmp_path_factory.mktemp("two")
    _ctc, toml, npy = tiny
    files = series["hybrid"] + series["noclip"]
    out, bdc = tmp / "r.json", tmp / "bd.csv"
    argv = ["ctc", "compare", str(npy), *map(str, files), "-p", str(toml), "--json", str(out),
            "--bd-csv", str(bdc)]  # fmt: skip
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(argv) == 0
    return json.loads(out.read_text()), list(csv.DictReader(bdc.open())), buf.getvalue()


def test_bd_psnr_and_bd_rate_equal_an_independent_bjontegaard(two_codecs):
    doc, _rows, text = two_codecs
    a, t = doc["curves"]["tiny_hybrid"], doc["curves"]["tiny_noclip"]
    got = {(b["metric"], b["colour"]): b for b in doc["bd"]}
    assert {m for m, _c in got} == {"psnr", "ssim", "vifp", "snr_hol"}
    for (m, c), b in got.items():
        k = doc["colours"].index(c)
        ra, rt = np.array(a["rates_bpp"]), np.array(t["rates_bpp"])
        assert b["bd"] == pytest.approx(indep.bd_psnr(ra, a[m][k], rt, t[m][k]), abs=1e-10)
        want = indep.bd_rate(ra, a[m][k], rt, t[m][k])
        assert b["bd_rate_percent"] == pytest.approx(want, abs=1e-8)
        assert b["fit"] == "cubic" and b["rate_axis"] == "total"
        assert f"BD {m} {c}: tiny_noclip vs tiny_hybrid: {b['bd']:+.4f}" in text
        assert f"BD-rate {b['bd_rate_percent']:+.2f} %" in text
    assert "not unique" not in text  # four points: the unique least-squares cubic


def test_the_per_view_table_and_its_mean(two_codecs):
    doc, rows, text = two_codecs
    n = len(doc["viewpoints"])
    a, t = doc["curves"]["tiny_hybrid"], doc["curves"]["tiny_noclip"]
    views = [r for r in doc["bd_views"] if r["metric"] == "psnr"]
    assert len(views) == n * 3
    for r in views:
        k = doc["colours"].index(r["colour"])
        ya, yt = a["views"]["psnr"][r["view"]][k], t["views"]["psnr"][r["view"]][k]
        assert r["bd"] == pytest.approx(
            indep.bd_psnr(np.array(a["rates_bpp"]), ya, np.array(t["rates_bpp"]), yt), abs=1e-10
        )
    for s in doc["bd_views_summary"]:
        per = [r["bd"] for r in doc["bd_views"]
               if (r["metric"], r["colour"]) == (s["metric"], s["colour"])]  # fmt: skip
        mean_curve = next(b for b in doc["bd"]
                          if (b["metric"], b["colour"]) == (s["metric"], s["colour"]))  # fmt: skip
        # linear in the metric values: the mean of the table is the fit of the mean curve
        assert s["bd_mean"] == pytest.approx(np.mean(per), abs=1e-12)
        assert s["bd_mean"] == pytest.approx(mean_curve["bd"], abs=1e-9)
        assert s["bd_min"] == min(per) and s["bd_max"] == max(per)
    # the CSV: one row per metric, view and colour, the summaries, the mean-curve rows
    psnr_r = [r for r in rows if (r["metric"], r["colour"]) == ("psnr", "R")]
    assert [r["view"] for r in psnr_r] == [*map(str, range(n)), "mean", "min", "max", "mean-curve"]
    assert "per view, tiny_noclip vs tiny_hybrid (the CTC's table)" in text


def test_three_points_fit_the_ctcs_cubic_and_say_so(tiny, series, tmp_path, capsys):
    files = series["hybrid"][1:] + series["noclip"][1:]
    doc = _run(tiny, files, tmp_path)
    text = capsys.readouterr().out
    assert "note: BD fit: cubic through 3 points: not unique" in text
    a, t = doc["curves"]["tiny_hybrid"], doc["curves"]["tiny_noclip"]
    assert len(a["rates_bpp"]) == 3
    for b in doc["bd"]:
        assert b["fit"].startswith("cubic through 3 points")
        k = doc["colours"].index(b["colour"])
        ra, rt = np.array(a["rates_bpp"]), np.array(t["rates_bpp"])
        ya, yt = a[b["metric"]][k], t[b["metric"]][k]
        assert b["bd"] == pytest.approx(indep.bd_psnr(ra, ya, rt, yt), abs=1e-9)
        assert b["bd_rate_percent"] == pytest.approx(indep.bd_rate(ra, ya, rt, yt), abs=1e-7)


def test_curves_that_do_not_overlap_are_refused_with_the_reason(tiny, series, tmp_path, capsys):
    low = _run(tiny, series["hybrid"], tmp_path, "--rates", 1, 2, 3, 4, name="low")
    assert low["bd"] == []
    anchor = tmp_path / "low.json"
    doc = _run(tiny, series["noclip"], tmp_path, "--rates", 10, 20, 30, 40, "--anchor", anchor)
    text = capsys.readouterr().out
    refused = [r for r in doc["bd_refused"] if r["what"] == "bd"]
    assert refused and all("rate ranges do not overlap (1..4 and 10..40 bpp)" in r["reason"]
                           for r in refused)  # fmt: skip
    assert "BD bd psnr R: tiny_noclip vs tiny_hybrid: refused: rates: the two rate ranges" in text
    assert "BD bd per view: tiny_noclip vs tiny_hybrid: 108 entries of the table refused" in text
    # the BD-rate needs overlapping quality instead: both curves span similar PSNRs
    assert {b["metric"] for b in doc["bd"]} >= {"psnr"}
    assert all(b["bd"] is None and b["bd_rate_percent"] is not None for b in doc["bd"])


def test_each_colour_uses_its_own_rates(tiny, series, tmp_path, capsys):
    files = series["hybrid"]
    per = [f"{b},{b},{b}" for b in (2 * x for x in BITS)]
    base = _run(tiny, files, tmp_path, "--codec", "a", "--rates", *per, name="base")
    curve = base["curves"]["a"]
    assert curve["rates_bpp"] == [6.0 * b for b in BITS]
    assert curve["rates_bpp_colour"] == [[2.0 * b for b in BITS]] * 3
    # the same files, red twice as expensive: BD-rate +100 % for red (the same quality at
    # twice the rate, exactly), 0 for green and blue, whatever the fit
    dear = [f"{2 * b},{b},{b}" for b in (2 * x for x in BITS)]
    doc = _run(tiny, files, tmp_path, "--codec", "b", "--rates", *dear,
               "--anchor", tmp_path / "base.json")  # fmt: skip
    for b in (b for b in doc["bd"] if b["metric"] == "psnr"):
        assert b["rate_axis"] == "colour"
        want = 100.0 if b["colour"] == "R" else 0.0
        assert b["bd_rate_percent"] == pytest.approx(want, abs=1e-9)
    out = capsys.readouterr().out
    assert "tiny_hybrid_18bpp.npz (a, 18 bpp (6 + 6 + 6))" in out
    assert "tiny_hybrid_18bpp.npz (b, 24 bpp (12 + 6 + 6))" in out


def test_a_rates_file_gives_each_colour_its_rate(tiny, series, tmp_path):
    table = tmp_path / "rates.csv"
    lines = ["file,R,G,B"] + [f"{f.name},{b},{b},{2 * b}" for f, b in zip(series["hybrid"], BITS,
                                                                       strict=True)]  # fmt: skip
    table.write_text("\n".join(lines) + "\n")
    doc = _run(tiny, series["hybrid"], tmp_path, "--rates-file", table)
    c = next(iter(doc["curves"].values()))
    assert c["rates_bpp_colour"] == [list(map(float, BITS))] * 2 + [[2.0 * b for b in BITS]]
    assert c["rates_bpp"] == [4.0 * b for b in BITS]


@pytest.mark.parametrize(
    ("content", "msg"),
    [
        ("name,rate\nx,1\n", "line 1: expected a 'file' column"),
        ("file,R,G\nx,1,2\n", "expected a 'rate_bpp' column or one per colour (R, G, B)"),
        ("file,rate_bpp\nx,-1\n", "line 2: expected a positive rate, got '-1'"),
        ("file,rate_bpp\nx,1\nx,2\n", "line 3: x is listed twice"),
    ],
)
def test_a_bad_rates_file_is_one_line_and_exit_2(content, msg, tiny, series, tmp_path, capsys):
    _ctc, toml, npy = tiny
    table = tmp_path / "rates.csv"
    table.write_text(content)
    argv = ["ctc", "compare", str(npy), str(series["hybrid"][0]), "-p", str(toml),
            "--rates-file", str(table)]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and str(table) in err and "\n" not in err, err


@pytest.mark.parametrize(
    ("rates", "msg"),
    [(["1,2"], "--rates: file 1: 2 colour rate(s) in '1,2', the hologram has 3"),
     (["1,x,2"], "--rates: file 1: expected a number, got 'x'"),
     (["0"], "--rates: file 1: expected a positive rate")],
)  # fmt: skip
def test_bad_colour_rates_are_one_line_and_exit_2(rates, msg, tiny, series, tmp_path, capsys):
    _ctc, toml, npy = tiny
    argv = ["ctc", "compare", str(npy), str(series["hybrid"][0]), "-p", str(toml), "--rates",
            *rates]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and "\n" not in err, err


def test_bd_of_identical_curves_is_zero_for_both_deltas(tiny, series, tmp_path):
    first = _run(tiny, series["hybrid"], tmp_path, name="first")
    doc = _run(tiny, series["hybrid"], tmp_path, "--anchor", tmp_path / "first.json")
    assert first["bd"] == [] and doc["bd"]
    for b in doc["bd"] + doc["bd_views"]:
        assert abs(b["bd"]) < 1e-9 and abs(b["bd_rate_percent"]) < 1e-7
    assert not math.isnan(doc["bd_views_summary"][0]["bd_mean"])


def test_each_decoded_result_carries_its_codecs_bd_for_the_compare_page(tiny, series, two_codecs):
    from hol2lfd_qt.ctc.compare import compare_files
    from hol2lfd_qt.progress import drive

    ctc, _toml, npy = tiny
    specs = [(p, None, "hybrid") for p in series["hybrid"]]
    specs += [(p, None, "noclip") for p in series["noclip"]]
    specs = [(p, 6.0 * b, c) for (p, _r, c), b in zip(specs, BITS * 2, strict=True)]
    res = drive(compare_files(ctc, npy, specs, keep_images=False))
    doc, _rows, _text = two_codecs
    want = {b["colour"]: b for b in doc["bd"] if b["metric"] == "psnr"}
    for d in res.decoded:
        if d.codec == "hybrid":
            assert d.bd is None
            continue
        assert d.bd["anchor"] == "hybrid"
        for k, c in enumerate(res.colours):
            assert d.bd["psnr_db"][k] == pytest.approx(want[c]["bd"], abs=1e-12)
            assert d.bd["rate_percent"][k] == pytest.approx(want[c]["bd_rate_percent"], abs=1e-9)


def test_an_older_anchor_without_per_view_values_still_gives_the_mean_bd(
    tiny, series, tmp_path, capsys
):
    first = _run(tiny, series["hybrid"], tmp_path, "--codec", "old", name="first")
    for c in first["curves"].values():  # as written before the per-view table existed
        for key in ("views", "view_labels", "rates_bpp_colour", "ussim_hol"):
            del c[key]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(first))
    doc = _run(tiny, series["noclip"], tmp_path, "--anchor", old)
    assert {b["metric"] for b in doc["bd"]} == {"psnr", "ssim", "vifp", "snr_hol"}
    assert doc["bd_views"] == []
    assert any("no per-view values" in r["reason"] for r in doc["bd_refused"])
    assert "refused: a curve has no per-view values" in capsys.readouterr().out


def test_the_rd_plot_draws_each_colour_against_its_own_rates():
    from hol2lfd_qt.ctc.rdplot import rd_figure

    curve = {"rates_bpp": [3.0, 6.0], "rates_bpp_colour": [[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]],
             "psnr": [[30, 31], [32, 33], [34, 35]]}  # fmt: skip
    curve["rates_bpp_colour"][0] = [0.5, 3.0]
    ax = rd_figure({"c": curve}, ["R", "G", "B"], metrics=["psnr"]).axes[0]
    assert [list(line.get_xdata()) for line in ax.lines] == [[0.5, 3.0], [1.0, 2.0], [1.0, 2.0]]
    assert ax.get_xlabel() == "rate [bpp] (each colour's own)"
    total = dict(curve, rates_bpp_colour=None)
    ax = rd_figure({"c": total}, ["R", "G", "B"], metrics=["psnr"]).axes[0]
    assert [list(line.get_xdata()) for line in ax.lines] == [[3.0, 6.0]] * 3
    assert ax.get_xlabel() == "rate [bpp]"
