"""What a batch refuses before it runs: names one folder would hold twice, and a report
file that would replace a user's file (issue 25, "Also")."""

from __future__ import annotations

import json

import pytest

from hol2lfd_qt.batch import load_job_file
from hol2lfd_qt.batch.report import BatchReport
from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import ParameterError, PresetError


def _jobs_toml(holo_dir, names) -> str:
    body = f'format = 1\ndata_dir = "{holo_dir}"\n'
    for n in names:
        body += (
            f'[[job]]\nname = "{n}"\npreset = "demo"\nreal = "alpha_real.exr"\n'
            'imag = "alpha_imag.exr"\n'
            "sweep = { distance_m = 5.3125e-05, cols = 2, rows = 1 }\n"
            "quilt = { width = 64, height = 32 }\n"
        )
    return body


@pytest.mark.parametrize(("a", "b"), [("a", "A"), ("Scene", "sCENE"), ("straße", "STRASSE")])
def test_job_names_differing_only_in_case_are_refused(tmp_path, holo_dir, a, b):
    p = tmp_path / "jobs.toml"
    p.write_text(_jobs_toml(holo_dir, [a, "other", b]), encoding="utf-8")
    with pytest.raises(PresetError) as info:
        load_job_file(p)
    err = info.value
    assert err.field == "name" and err.path == p
    assert f"jobs {a!r}" in err.reason and f"and {b!r}" in err.reason
    assert "differ only in case" in err.reason


def test_case_collision_through_the_cli_is_one_line(tmp_path, holo_dir, capsys):
    p = tmp_path / "jobs.toml"
    p.write_text(_jobs_toml(holo_dir, ["a", "A"]))
    assert main(["batch", str(p), "-o", str(tmp_path / "out"), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "differ only in case" in err and str(p) in err
    assert not (tmp_path / "out").exists()


def test_exact_duplicates_keep_their_message(tmp_path, holo_dir):
    p = tmp_path / "jobs.toml"
    p.write_text(_jobs_toml(holo_dir, ["a", "a"]))
    with pytest.raises(PresetError, match="two jobs are named 'a'"):
        load_job_file(p)


def test_different_names_pass(tmp_path, holo_dir):
    p = tmp_path / "jobs.toml"
    p.write_text(_jobs_toml(holo_dir, ["a", "b", "a1"]))
    assert [j.name for j in load_job_file(p)] == ["a", "b", "a1"]


# -- --report ---------------------------------------------------------------------------------


def _run(tmp_path, holo_dir, *extra) -> int:
    p = tmp_path / "jobs.toml"
    p.write_text(_jobs_toml(holo_dir, ["a"]))
    return main(["batch", str(p), "-o", str(tmp_path / "out"), "--workers", "1", *extra])


def test_report_refuses_a_users_file_before_the_run(tmp_path, holo_dir, capsys):
    mine = tmp_path / "notes.json"
    mine.write_text('{"my": "notes"}')
    assert _run(tmp_path, holo_dir, "--report", str(mine)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--report" in err and str(mine) in err
    assert "--overwrite" in err
    assert mine.read_text() == '{"my": "notes"}'
    assert not (tmp_path / "out").exists()  # refused before any work


def test_report_replaces_an_earlier_report_and_overwrite_replaces_any_file(tmp_path, holo_dir):
    rep = tmp_path / "rep.json"
    assert _run(tmp_path, holo_dir, "--report", str(rep)) == 0
    first = json.loads(rep.read_text())
    assert [j["state"] for j in first["jobs"]] == ["rendered"]
    assert _run(tmp_path, holo_dir, "--report", str(rep)) == 0  # its own report: replaced
    assert [j["state"] for j in json.loads(rep.read_text())["jobs"]] == ["skipped"]
    other = tmp_path / "other.txt"
    other.write_text("mine")
    assert _run(tmp_path, holo_dir, "--report", str(other), "--overwrite") == 0
    assert json.loads(other.read_text())["format"] == 1


@pytest.mark.parametrize("kind", ["folder", "fifo"])
def test_report_target_that_is_not_a_file_is_refused_even_with_overwrite(tmp_path, kind):
    import os

    p = tmp_path / "rep.json"
    if kind == "folder":
        p.mkdir()
    else:
        os.mkfifo(p)
    with pytest.raises(ParameterError, match="not a regular file") as info:
        BatchReport.check_target(p, overwrite=True)
    assert info.value.field == "--report"


@pytest.mark.parametrize(
    "text",
    ['{"format": 1, "jobs": []}', '{"format": 2, "summary": {}, "jobs": []}', "[1]", "{", ""],
)
def test_only_a_whole_report_counts_as_ours(tmp_path, text):
    p = tmp_path / "r.json"
    p.write_text(text)
    with pytest.raises(ParameterError, match="not a batch report"):
        BatchReport.check_target(p)
    p.write_text('{"format": 1, "summary": {"jobs": 0}, "jobs": []}')
    assert BatchReport.check_target(p) == p


# -- --dashboard ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "address"),
    [
        (":8797", "127.0.0.1:8797"),  # Dask reads an empty host as every interface
        ("127.0.0.1:8787", "127.0.0.1:8787"),
        ("localhost:0", "localhost:0"),
        ("[::1]:8787", "[::1]:8787"),
        (None, None),
    ],
)
def test_dashboard_address_empty_host_is_loopback(text, address):
    from hol2lfd_qt.batch.dask_runner import dashboard_address

    assert dashboard_address(text) == address


@pytest.mark.parametrize("text", ["8787", "host:", "host:x", ":99999", ":-1", ""])
def test_dashboard_address_refused_with_the_flag(text):
    from hol2lfd_qt.batch.dask_runner import dashboard_address

    with pytest.raises(ParameterError, match="expected HOST:PORT") as info:
        dashboard_address(text)
    assert info.value.field == "--dashboard"
