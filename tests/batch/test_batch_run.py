"""Batch runs of small synthetic jobs: failures, report, resume, re-render, Dask parity."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hol2lfd_qt.app.presets import sha256_file
from hol2lfd_qt.batch import MANIFEST_NAME, run_batch
from hol2lfd_qt.progress import CancelToken, drive


def _files(folder):
    """{relative path: sha256} of every visible file under ``folder`` except the manifest."""
    return {
        p.relative_to(folder).as_posix(): sha256_file(p)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
        and p.name != MANIFEST_NAME
        and not any(part.startswith(".") for part in p.relative_to(folder).parts)
    }


def _run(jobs, out, **kw):
    events = []
    report = drive(run_batch(jobs, out_dir=out, **kw), events.append)
    return report, events


@pytest.fixture
def first_run(three_jobs, tmp_path):
    out = tmp_path / "out"
    report, events = _run(three_jobs, out, workers=2)
    return three_jobs, out, report, events


def test_three_jobs_two_outputs_one_failure(first_run):
    jobs, out, report, events = first_run
    states = {j.name: j.state for j in report.jobs}
    assert states == {"alpha": "rendered", "beta": "rendered", "gamma": "failed"}
    gamma = report["gamma"]
    assert "gamma_imag.exr" in gamma.reason and "not found" in gamma.reason
    assert not (out / "gamma").exists()
    for name in ("alpha", "beta"):
        rep = report[name]
        assert rep.views_rendered == 4
        files = {o.file for o in rep.outputs}
        # four NRSH-named views, views.json and the quilt with its sidecar
        assert sum(f.startswith(f"{name}/views/") and f.endswith(".png") for f in files) == 4
        assert f"{name}/views/views.json" in files
        assert f"{name}/{name}_qs2x2a1.png" in files
        for o in rep.outputs:  # the report's checksums are those of the files on disk
            assert sha256_file(out / o.file) == o.sha256
        doc = json.loads((out / name / "views" / "views.json").read_text())
        assert [v["h_angle_deg"] for v in doc["views"]] == pytest.approx([-20, -20 / 3, 20 / 3, 20])
    # no staging folders left behind
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    # progress: every job reached a final state through "job" events, views were counted
    final = {e.payload.name: e.payload.state for e in events if e.stage == "job"}
    assert final == states
    view_events = [e for e in events if e.stage == "view"]
    assert len(view_events) == 8 and view_events[-1].done == view_events[-1].total == 8


def test_report_is_complete_json(first_run, tmp_path):
    jobs, out, report, _ = first_run
    path = report.write(tmp_path / "report.json")
    doc = json.loads(path.read_text())
    assert doc["summary"]["jobs"] == 3
    assert (doc["summary"]["rendered"], doc["summary"]["failed"]) == (2, 1)
    assert doc["summary"]["views_rendered"] == 8
    by = {j["name"]: j for j in doc["jobs"]}
    for name in ("alpha", "beta"):
        j = by[name]
        assert j["parameters"]["sweep"]["cols"] == 2
        assert j["parameters"]["sweep"]["h_range_deg"] == [-20.0, 20.0]
        assert j["inputs"]["real"]["sha256"] == sha256_file(
            jobs[0].real.parent / f"{name}_real.exr"
        )
        assert j["timings"]["total_s"] > 0 and j["timings"]["sweep_s"] > 0
        assert j["peak_rss_bytes"] > 0 and j["worker"]
        assert len(j["clip"]) == 2 and j["clip"][1] > j["clip"][0]
    assert by["gamma"]["state"] == "failed" and by["gamma"]["reason"]
    assert by["gamma"]["outputs"] == []


def test_rerun_renders_nothing(first_run):
    jobs, out, report, _ = first_run
    before = {p: (out / p).stat().st_mtime_ns for p in _files(out)}
    again, events = _run(jobs, out, workers=2)
    assert [j.state for j in again.jobs] == ["skipped", "skipped", "failed"]
    assert again.views_rendered == 0
    assert not [e for e in events if e.stage == "view"]
    assert {p: (out / p).stat().st_mtime_ns for p in _files(out)} == before
    assert {o.file for o in again["alpha"].outputs} == {o.file for o in report["alpha"].outputs}


def test_changed_angle_rerenders_only_that_job(first_run):
    jobs, out, report, _ = first_run
    alpha_before = _files(out / "alpha")
    beta_before = {p: (out / "beta" / p).stat().st_mtime_ns for p in _files(out / "beta")}
    changed = [jobs[0], jobs[1].with_sweep(h_range_deg=(-10.0, 10.0)), jobs[2]]
    again, _ = _run(changed, out, workers=2)
    assert [j.state for j in again.jobs] == ["skipped", "rendered", "failed"]
    assert "sweep.h_range_deg" in again["beta"].reason
    assert _files(out / "alpha") == alpha_before
    doc = json.loads((out / "beta" / "views" / "views.json").read_text())
    assert [v["h_angle_deg"] for v in doc["views"]] == pytest.approx([-10, -10 / 3, 10 / 3, 10])
    # the old ±20° views are gone, not left beside the new ones
    names = set(_files(out / "beta"))
    assert len([n for n in names if n.endswith(".png") and n.startswith("views/")]) == 4
    assert not any("_20_0_" in n for n in names)
    assert set(beta_before) != names
    # and a third run is again a no-op
    third, _ = _run(changed, out, workers=2)
    assert [j.state for j in third.jobs] == ["skipped", "skipped", "failed"]


def test_modified_output_is_rerendered(first_run):
    jobs, out, _, _ = first_run
    victim = next((out / "alpha" / "views").glob("*.png"))
    original = victim.read_bytes()
    victim.write_bytes(original[:-10])
    again, _ = _run(jobs[:1], out, workers=1)
    assert again["alpha"].state == "rendered"
    assert "output modified" in again["alpha"].reason
    assert victim.read_bytes() == original  # deterministic: the same bytes come back


def test_failing_job_does_not_stop_the_others(holo_dir, make_job, tmp_path):
    """A job that fails inside the worker (aperture out of the hologram) is reported with
    the optics' reason, the other job renders."""
    good = make_job(holo_dir, "alpha")
    bad = make_job(holo_dir, "beta", h_range_deg=(-60.0, 60.0))
    report, _ = _run([good, bad], tmp_path / "out", workers=2)
    assert report["alpha"].state == "rendered"
    assert report["beta"].state == "failed"
    assert report["beta"].error_type == "ApertureOutOfBounds"
    assert "fit" in report["beta"].reason
    # the largest angle that fits comes back from the worker process, and it does fit
    mx = report["beta"].max_angle_deg
    assert isinstance(mx, float) and 0 < mx < 60 and f"±{mx:g}°" in report["beta"].reason
    assert report["beta"].to_dict()["max_angle_deg"] == mx
    fixed = make_job(holo_dir, "beta", h_range_deg=(-mx, mx))
    again, _ = _run([fixed], tmp_path / "out", workers=1)
    assert again["beta"].state == "rendered"


def test_views_match_a_direct_sweep(holo_dir, make_job, tmp_path):
    """The batch writes what the optics sweep writes for the same job (no private copy
    of the pipeline): same view files, byte for byte."""
    from hol2lfd_qt.io.exr import read_pair
    from hol2lfd_qt.optics.sweep import run_sweep, write_sweep

    job = make_job(holo_dir, "gamma")
    report, _ = _run([job], tmp_path / "out", workers=1)
    assert report["gamma"].state == "rendered"
    holo = read_pair(
        job.real,
        job.imag,
        pitch=job.config.pixel_pitch,
        wavelengths=job.config.wlen,
        name=job.hologram_name,
    )
    direct = tmp_path / "direct"
    write_sweep(drive(run_sweep(holo, job.config, job.sweep)), holo, job.config, direct)
    assert _files(direct) == _files(tmp_path / "out" / "gamma" / "views")


def test_quilt_tiles_follow_the_views(holo_dir, make_job, tmp_path):
    """Tile i of the quilt is view i (DESIGN.md §7: view 0 bottom-left): for a scene with
    points at two depths the views differ by parallax, and each tile correlates best with
    its own view, area-averaged to the tile grid."""
    from PIL import Image

    from hol2lfd_qt.io.png import read_png
    from hol2lfd_qt.quilt import QuiltLayout, split

    job = make_job(holo_dir, "beta")
    out = tmp_path / "out"
    _run([job], out, workers=1)
    quilt = np.asarray(Image.open(out / "beta" / "beta_qs2x2a1.png"))
    tiles = [t.astype(np.float64).sum(axis=2) for t in split(quilt, QuiltLayout(2, 2, 64, 64))]
    doc = json.loads((out / "beta" / "views" / "views.json").read_text())
    views = {}
    for v in doc["views"]:
        img = read_png(out / "beta" / "views" / v["file"]).astype(np.float32).sum(axis=2)
        # any engine's view size: area-average to the 32 x 32 tile grid
        small = Image.fromarray(img, mode="F").resize((32, 32), Image.Resampling.BOX)
        views[v["index"]] = np.asarray(small, dtype=np.float64)

    def ncc(a, b):
        a, b = a - a.mean(), b - b.mean()
        return float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum()))

    for i, tile in enumerate(tiles):
        scores = [ncc(tile, views[k]) for k in range(4)]
        assert int(np.argmax(scores)) == i, scores
        assert scores[i] > 0.9


def test_cancel_before_start_renders_nothing(holo_dir, make_job, tmp_path):
    tok = CancelToken()
    tok.cancel()
    report, _ = _run([make_job(holo_dir, "alpha")], tmp_path / "out", workers=1, cancel=tok)
    assert report["alpha"].state == "cancelled"
    assert not (tmp_path / "out" / "alpha").exists()


def test_dask_local_cluster_gives_identical_bytes(first_run, tmp_path):
    """The same batch on a Dask LocalCluster with 2 worker processes."""
    pytest.importorskip("distributed")
    jobs, out, report, _ = first_run
    dask_out = tmp_path / "dask"
    dreport, _ = _run(jobs, dask_out, scheduler="local", workers=2, processes=True)
    assert [j.state for j in dreport.jobs] == ["rendered", "rendered", "failed"], [
        (j.name, j.state, j.reason) for j in dreport.jobs
    ]
    assert dreport.scheduler == "dask-local"
    local_files, dask_files = _files(out), _files(dask_out)
    assert local_files and local_files == dask_files, (sorted(local_files), sorted(dask_files))
    assert len({j.worker for j in dreport.rendered}) >= 1


def test_cancel_mid_run_leaves_no_partial_output(tmp_path):
    """Cancel as soon as the first view of a 64-view job completes: the running job stops
    between FFT steps, is reported cancelled, and leaves neither its folder nor a manifest
    entry. (256², so the remaining 63 views take far longer than
    the cancel needs to arrive.)"""
    from hol2lfd_qt.app.presets import QuiltSpec
    from hol2lfd_qt.batch import Job
    from hol2lfd_qt.io.exr import write_pair
    from hol2lfd_qt.optics.params import SweepParams
    from hol2lfd_qt.synth import PointSource, point_cloud_hologram, scaled_distance

    z = scaled_distance(256)
    holo = point_cloud_hologram([PointSource(0, 0, z)], shape=(256, 256))
    real, imag = write_pair(holo, tmp_path, name="big")
    from hol2lfd_qt.io.nrsh_config import NRSHConfig

    cfg = NRSHConfig(
        wlen=holo.wavelengths,
        pixel_pitch=holo.pitch,
        zero_pad=True,
        apod=True,
        perc_clip=True,
        perc_value=97,
        hist_stretch=True,
        name="big",
    )
    job = Job(
        name="big",
        real=real,
        imag=imag,
        config=cfg,
        sweep=SweepParams(distance_m=z, cols=8, rows=8),
        quilt=QuiltSpec(64, 64),
    )
    tok = CancelToken()
    out = tmp_path / "out"
    gen = run_batch([job], out_dir=out, workers=1, cancel=tok)
    views_seen = 0
    try:
        while True:
            ev = next(gen)
            if ev.stage == "view":
                views_seen += 1
                tok.cancel()
    except StopIteration as stop:
        report = stop.value
    assert report["big"].state == "cancelled", report["big"].reason
    assert 1 <= views_seen < 64
    assert not (out / "big").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".partial")]
    assert "big" not in json.loads((out / MANIFEST_NAME).read_text())["jobs"]


def test_dask_joins_an_existing_scheduler(holo_dir, make_job, tmp_path):
    """``scheduler=ADDRESS`` joins a running cluster (here a threaded LocalCluster)."""
    distributed = pytest.importorskip("distributed")
    import logging

    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        host="127.0.0.1",
        protocol="tcp://",
        dashboard_address="127.0.0.1:0",
        silence_logs=logging.ERROR,
    ) as cl:
        report, _ = _run(
            [make_job(holo_dir, "alpha")], tmp_path / "out", scheduler=cl.scheduler_address
        )
    assert report["alpha"].state == "rendered", report["alpha"].reason
    assert report.scheduler == f"dask:{cl.scheduler_address}"
    local, _ = _run([make_job(holo_dir, "alpha")], tmp_path / "local", workers=1)
    assert _files(tmp_path / "out") == _files(tmp_path / "local")


def test_unreachable_scheduler_is_a_clear_error(holo_dir, make_job, tmp_path):
    from hol2lfd_qt.batch import dask_runner
    from hol2lfd_qt.errors import ParameterError

    pytest.importorskip("distributed")
    with pytest.raises(ParameterError, match="scheduler"):
        dask_runner.open_client("tcp://127.0.0.1:9", timeout_s=2)
