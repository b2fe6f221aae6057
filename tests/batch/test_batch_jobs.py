"""Building batches: presets, TOML/JSON job files, folder scans; keys; CLI."""

from __future__ import annotations

import json
import os

import pytest

from hol2lfd_qt.app.presets import load_preset
from hol2lfd_qt.batch import Job, jobs_from_args, jobs_from_folder, load_job_file
from hol2lfd_qt.batch.local import default_workers
from hol2lfd_qt.batch.manifest import changed_fields
from hol2lfd_qt.cli import main
from hol2lfd_qt.errors import PresetError


def test_job_from_preset_name(tmp_path):
    (job,) = jobs_from_args(["dices4k"], data_dir=tmp_path)
    pr = load_preset("dices4k")
    assert job.name == "dices4k" and job.real == tmp_path / "dices4k_real.exr"
    assert job.sweep == pr.sweep and job.config == pr.config
    assert job.n_views == 48


def test_job_file_toml_with_overrides(tmp_path, holo_dir):
    cfg = tmp_path / "mine.txt"
    cfg.write_text("wlen : 640e-9, 532e-9, 473e-9\npixel_pitch : 0.4e-6\nmethod : ASM\n")
    (tmp_path / "jobs.toml").write_text(f'''
format = 1
data_dir = "{holo_dir}"

[[job]]
preset = "dices4k"
sweep = {{ h_range_deg = [-22.0, 22.0] }}
config = {{ perc_value = 98 }}

[[job]]
name = "mine"
real = "alpha_real.exr"
imag = "alpha_imag.exr"
config = {{ file = "{cfg}" }}
sweep = {{ distance_m = 5e-5, cols = 2, rows = 1, aperture_deg = 4.0 }}
quilt = {{ width = 64, height = 32 }}
output = {{ views = false }}
colour = "G"
''')
    a, b = load_job_file(tmp_path / "jobs.toml")
    assert a.name == "dices4k" and a.sweep.h_range_deg == (-22.0, 22.0)
    assert a.sweep.cols == 8 and a.sweep.distance_m == 0.0017  # the rest from the preset
    assert a.config.perc_value == 98 and a.config.apod  # override on top of dices4k_000
    assert a.real == holo_dir / "dices4k_real.exr"
    assert b.real == holo_dir / "alpha_real.exr" and b.hologram_name == "alpha"
    assert (b.sweep.cols, b.sweep.rows, b.sweep.aperture_deg) == (2, 1, 4.0)
    assert b.config.name == "mine" and not b.config.apod
    assert (b.quilt.width, b.output.views, b.colour) == (64, False, "G")


def test_job_file_json(tmp_path, holo_dir):
    doc = {
        "format": 1,
        "jobs": [
            {
                "name": "a",
                "preset": "demo",
                "real": str(holo_dir / "alpha_real.exr"),
                "imag": str(holo_dir / "alpha_imag.exr"),
                "sweep": {"cols": 2, "rows": 2},
            },
        ],
    }
    (tmp_path / "jobs.json").write_text(json.dumps(doc))
    (job,) = jobs_from_args([tmp_path / "jobs.json"])
    assert job.name == "a" and job.sweep.n_views == 4
    assert job.sweep.distance_m == load_preset("demo").sweep.distance_m


@pytest.mark.parametrize(
    "body, field",
    [
        ('[[job]]\npreset = "dices4k"\nsweep = { cols = 0 }\n', "job[0].sweep.cols"),
        ('[[job]]\npreset = "dices4k"\nspeed = 3\n', "job[0].speed"),
        ('[[job]]\npreset = "no-such"\n', "job[0].preset"),
        ('[[job]]\nreal = "a_real.exr"\nimag = "a_imag.exr"\n', "job[0].config"),
        ('[[job]]\npreset = "dices4k"\nquilt = { size = 3 }\n', "job[0].quilt.size"),
        ('[[job]]\npreset = "dices4k"\nconfig = { perc_value = 300 }\n', "job[0].config"),
        ('[[job]]\npreset = "dices4k"\ncolour = "X"\n', "job[0].colour"),
        ('[[job]]\npreset = "dices4k"\n[[job]]\npreset = "dices4k"\n', "name"),
        ('format = 2\n[[job]]\npreset = "dices4k"\n', "format"),
        ('title = "x"\n', "job"),
    ],
)
def test_bad_job_file_names_the_field(tmp_path, body, field):
    p = tmp_path / "jobs.toml"
    p.write_text(body)
    with pytest.raises(PresetError) as exc:
        load_job_file(p)
    assert exc.value.field == field, str(exc.value)
    assert str(p) in str(exc.value)


def test_folder_scan_applies_one_preset(holo_dir):
    jobs = jobs_from_folder(holo_dir, "dices4k")
    assert [j.name for j in jobs] == ["alpha", "beta", "gamma"]
    assert all(j.sweep == load_preset("dices4k").sweep for j in jobs)
    assert [j.quilt_name for j in jobs] == ["alpha", "beta", "gamma"]
    with pytest.raises(PresetError, match="needs --preset"):
        jobs_from_args([holo_dir])


def test_key_changes_with_every_parameter_and_only_then(holo_dir, make_job):
    job = make_job(holo_dir, "alpha")
    assert job.key() == make_job(holo_dir, "alpha").key()
    # moving the data does not change what is rendered
    assert job.replace(real=holo_dir / "x" / "alpha_real.exr").key() == job.key()
    variants = [
        job.with_sweep(h_range_deg=(-19.0, 20.0)),
        job.with_sweep(aperture_deg=5.0),
        job.with_sweep(view="orthographic"),
        job.replace(colour="R"),
        job.replace(config=job.config.with_overrides(perc_value=98.0)),
    ]
    keys = {v.key() for v in variants}
    assert job.key() not in keys and len(keys) == len(variants)
    assert changed_fields(job.parameters(), variants[0].parameters()) == ["sweep.h_range_deg"]


def test_bad_job_names():
    from hol2lfd_qt.io.nrsh_config import NRSHConfig
    from hol2lfd_qt.optics.params import SweepParams

    cfg = NRSHConfig(wlen=(5e-7,), pixel_pitch=(1e-6, 1e-6))
    for bad in ("", "a/b", ".hidden"):
        with pytest.raises(PresetError):
            Job(name=bad, real="a", imag="b", config=cfg, sweep=SweepParams(distance_m=1e-3))


def test_default_workers_respects_cores_jobs_and_memory(holo_dir, make_job):
    jobs = [make_job(holo_dir, n) for n in ("alpha", "beta", "gamma")]
    n = default_workers(jobs)
    assert 1 <= n <= min(3, os.cpu_count())
    assert default_workers(jobs[:1]) == 1
    # a machine with memory for one job's estimated peak only gets one worker
    from hol2lfd_qt.batch.local import job_memory_bytes

    assert default_workers(jobs, available_bytes=int(job_memory_bytes(jobs[0]) * 1.6)) == 1


def test_cli_batch_runs_reports_and_resumes(holo_dir, tmp_path, capsys):
    (tmp_path / "jobs.toml").write_text(f'''
format = 1
data_dir = "{holo_dir}"
[[job]]
name = "a"
preset = "demo"
real = "alpha_real.exr"
imag = "alpha_imag.exr"
sweep = {{ distance_m = 5.3125e-05, cols = 2, rows = 2 }}
quilt = {{ width = 64, height = 64 }}
[[job]]
name = "missing"
preset = "demo"
real = "nope_real.exr"
imag = "nope_imag.exr"
sweep = {{ distance_m = 5.3125e-05, cols = 2, rows = 2 }}
quilt = {{ width = 64, height = 64 }}
''')
    out, rep = tmp_path / "out", tmp_path / "rep.json"
    rc = main(
        [
            "batch",
            str(tmp_path / "jobs.toml"),
            "-o",
            str(out),
            "--workers",
            "1",
            "--report",
            str(rep),
        ]
    )
    captured = capsys.readouterr()
    assert rc == 1  # one job failed
    assert "missing: failed" in captured.err and "nope_real.exr" in captured.err
    doc = json.loads(rep.read_text())
    assert [j["state"] for j in doc["jobs"]] == ["rendered", "failed"]
    assert (out / "a" / "demo2048_qs2x2a1.png").is_file()
    rc = main(["batch", str(tmp_path / "jobs.toml"), "-o", str(out), "--workers", "1"])
    doc = json.loads((out / "batch-report.json").read_text())
    assert [j["state"] for j in doc["jobs"]] == ["skipped", "failed"]
    assert main(["batch", "dices4k", "--workers", "0"]) == 2
    assert main(["batch", str(tmp_path / "jobs.toml"), "--dry-run"]) == 0


def test_args_tell_preset_files_from_job_files(tmp_path, holo_dir):
    """A .toml with [[job]] tables is a job file; any other .toml is a preset."""
    import shutil

    from hol2lfd_qt.paths import presets_dir

    preset = tmp_path / "presets" / "dices8k.toml"
    preset.parent.mkdir()
    shutil.copy(presets_dir() / "dices8k.toml", preset)
    text = preset.read_text().replace(
        'file = "../configs/bcom/dices8k.txt"',
        f'file = "{presets_dir().parent}/configs/bcom/dices8k.txt"',
    )
    preset.write_text(text)
    jobfile = tmp_path / "jobs.toml"
    jobfile.write_text(f'[[job]]\nname = "x"\npreset = "{preset}"\n')
    a, b = jobs_from_args([preset, jobfile], data_dir=holo_dir)
    assert (a.name, b.name) == ("dices8k", "x")
    assert a.real == holo_dir / "dices8k_real.exr"
    assert a.sweep == b.sweep == load_preset("dices8k").sweep


def test_dry_run_names_a_single_file_job_by_its_file(tmp_path, capsys):
    """A job on one .npy hologram is listed by that file (it read ``None + None``)."""
    import numpy as np

    from hol2lfd_qt.io.nrsh_config import NRSHConfig, save_config

    holo = tmp_path / "field.npy"
    np.save(holo, np.ones((32, 32), np.complex64))
    save_config(NRSHConfig(wlen=(633e-9,), pixel_pitch=(1e-6,)), tmp_path / "c.txt")
    (tmp_path / "jobs.toml").write_text(
        '[[job]]\nname = "one"\nhologram = "field.npy"\nvariable = "array"\n'
        '[job.config]\nfile = "c.txt"\n[job.sweep]\ndistance_m = 0.001\ncols = 2\nrows = 1\n',
        encoding="utf-8",
    )
    capsys.readouterr()
    assert main(["batch", str(tmp_path / "jobs.toml"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"one: {holo} (array), 2x1 views" in out and "None" not in out
