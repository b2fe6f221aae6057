"""Output folders are the user's: batch and sweep keep files they did not make, refuse a
folder holding them without --overwrite, never mix two runs, refuse reserved job names,
and ``batch --force`` re-renders."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from hol2lfd_qt.app.outputs import (
    RECORD,
    OutputExistsError,
    files_under,
    owned_files,
    staged_folder,
)
from hol2lfd_qt.cli import main

from .conftest import job_entry, sweep_args, write_jobs


def _views(folder):
    return sorted(p.name for p in folder.rglob("*.png") if "_qs" not in p.name)


def _no_hidden_leftovers(parent):
    left = [p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name]
    parts = [str(p) for p in parent.rglob("*.part*")]
    assert not left and not parts, (left, parts)


# -- batch ------------------------------------------------------------------------------------


def test_batch_keeps_a_precious_file_and_needs_overwrite(holo, tmp_path, capsys):
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, "j")])
    out = tmp_path / "out"
    (out / "j").mkdir(parents=True)
    (out / "j" / "precious.txt").write_text("x")
    assert main(["batch", jobs, "-o", str(out)]) == 1
    cap = capsys.readouterr()
    assert "precious.txt" in cap.err and "--overwrite" in cap.err
    assert files_under(out / "j") == {"precious.txt"}  # nothing rendered into it
    assert main(["batch", jobs, "-o", str(out), "--overwrite"]) == 0
    assert (out / "j" / "precious.txt").read_text() == "x"
    assert any("_qs2x1" in n for n in files_under(out / "j"))
    manifest = json.loads((out / "hol2lfd-manifest.json").read_text())
    recorded = {o["file"] for o in manifest["jobs"]["j"]["outputs"]}
    assert "j/precious.txt" not in recorded  # never counted as the batch's output
    _no_hidden_leftovers(out)


def test_rerender_replaces_only_its_own_files(holo, tmp_path):
    out = tmp_path / "out"
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, "j", cols=4)])
    assert main(["batch", jobs, "-o", str(out)]) == 0
    four = _views(out / "j")
    assert len(four) == 4
    (out / "j" / "notes.md").write_text("mine")
    # fewer views: the old four go, the user's note stays (with --overwrite: it is theirs)
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, "j", cols=2)])
    assert main(["batch", jobs, "-o", str(out)]) == 1  # notes.md is foreign
    assert _views(out / "j") == four
    assert main(["batch", jobs, "-o", str(out), "--overwrite"]) == 0
    two = _views(out / "j")
    assert len(two) == 2 and not set(two) & (set(four) - set(two))
    assert (out / "j" / "notes.md").read_text() == "mine"


def test_batch_repairs_a_damaged_output_it_recorded(holo, tmp_path):
    """The manifest names the batch's outputs: a damaged one is rendered again (the
    same name, the batch's file), unlike a file the batch never made."""
    out = tmp_path / "out"
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, "j")])
    assert main(["batch", jobs, "-o", str(out)]) == 0
    view = next((out / "j").rglob("*.png"))
    original = view.read_bytes()
    view.write_bytes(b"damaged")
    assert main(["batch", jobs, "-o", str(out)]) == 0
    assert view.read_bytes() == original


def test_sweep_treats_an_edited_output_as_the_users(holo, tmp_path):
    out = tmp_path / "s"
    assert _sweep(holo, out, "--cols", "2") == 0
    view = next(out.rglob("*.png"))
    view.write_bytes(b"edited by the user")
    assert view.relative_to(out).as_posix() not in owned_files(out)
    assert _sweep(holo, out, "--cols", "2") == 2  # it would replace their file
    assert view.read_bytes() == b"edited by the user"


def test_force_rerenders_a_current_job(holo, tmp_path, capsys):
    out = tmp_path / "out"
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, "j")])
    assert main(["batch", jobs, "-o", str(out)]) == 0
    assert main(["batch", jobs, "-o", str(out)]) == 0
    assert "j: skipped" in capsys.readouterr().out
    before = (out / "j").stat().st_ino
    assert main(["batch", jobs, "-o", str(out), "--force"]) == 0
    assert "j: rendered" in capsys.readouterr().out
    report = json.loads((out / "batch-report.json").read_text())
    (job,) = report["jobs"]
    assert job["state"] == "rendered" and job["reason"] == "forced"
    assert (out / "j").stat().st_ino != before  # a new folder swapped in


@pytest.mark.parametrize(
    "name", ["batch-report.json", "hol2lfd-manifest.json", "BATCH-REPORT.JSON", RECORD]
)
def test_reserved_job_names_are_refused(holo, tmp_path, capsys, name):
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, name)])
    assert main(["batch", jobs, "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "name" in err
    assert not (tmp_path / "out").exists() or not files_under(tmp_path / "out")


def test_batch_subprocess_reproduction_of_the_issue(holo, tmp_path):
    """The issue's recipe: mkdir -p out/j; echo x > out/j/precious.txt; batch -> kept."""
    jobs = write_jobs(tmp_path / "j.json", [job_entry(holo, "j")])
    (tmp_path / "out" / "j").mkdir(parents=True)
    (tmp_path / "out" / "j" / "precious.txt").write_text("x\n")
    r = subprocess.run(
        [sys.executable, "-m", "hol2lfd_qt.cli", "batch", jobs, "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert (tmp_path / "out" / "j" / "precious.txt").read_text() == "x\n"


# -- sweep ------------------------------------------------------------------------------------


def _sweep(holo, out, *extra):
    return main(sweep_args(holo, out, "--rows", "1", *extra))


def test_sweep_refuses_a_foreign_folder_and_never_mixes_runs(holo, tmp_path, capsys):
    out = tmp_path / "s"
    out.mkdir()
    (out / "precious.txt").write_text("x")
    assert _sweep(holo, out, "--cols", "4") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--overwrite" in err
    assert files_under(out) == {"precious.txt"}
    assert _sweep(holo, out, "--cols", "4", "--quilt", "--overwrite") == 0
    four = _views(out)
    assert len(four) == 4 and (out / "precious.txt").read_text() == "x"
    (out / "precious.txt").unlink()
    # a re-run into its own output needs no --overwrite, says so, and leaves no old view
    assert _sweep(holo, out, "--cols", "2") == 0
    assert "replaced the" in capsys.readouterr().err
    two = _views(out)
    assert len(two) == 2
    assert not any("_qs4x1" in n for n in files_under(out))  # the old quilt went too
    views = json.loads((out / "views.json").read_text())
    assert len(views["views"]) == 2
    _no_hidden_leftovers(tmp_path)


def test_a_cancelled_rerun_leaves_the_previous_result(holo, tmp_path):
    from hol2lfd_qt.app.parse import recipe_from_dict
    from hol2lfd_qt.app.pipeline import run_recipe_staged
    from hol2lfd_qt.errors import Cancelled
    from hol2lfd_qt.progress import CancelToken

    out = tmp_path / "s"
    assert _sweep(holo, out, "--cols", "2") == 0
    before = {p: (out / p).read_bytes() for p in files_under(out)}
    recipe = recipe_from_dict(job_entry(holo, "s", cols=4), base_dir=tmp_path)
    cancel = CancelToken()
    gen = run_recipe_staged(recipe, out, write_views=True, cancel=cancel)
    with pytest.raises(Cancelled):
        for ev in gen:
            if ev.stage == "views" and ev.done >= 1:
                cancel.cancel()
    assert {p: (out / p).read_bytes() for p in files_under(out)} == before
    _no_hidden_leftovers(tmp_path)


def test_the_record_holds_each_files_digest_without_reading_the_views_again(
    holo, tmp_path, monkeypatch
):
    """The writer hashes each view from the bytes it writes; the record reuses those
    digests (it reads back only the files nobody hashed: views.json and the quilt)."""
    import hashlib

    from hol2lfd_qt.app import outputs

    read_back = []
    real = outputs._sha256
    monkeypatch.setattr(outputs, "_sha256", lambda p: read_back.append(p.name) or real(p))
    out = tmp_path / "s"
    assert _sweep(holo, out, "--cols", "3", "--quilt") == 0
    record = json.loads((out / RECORD).read_text())["files"]
    views = _views(out)
    assert len(views) == 3 and set(views) <= set(record)
    for rel, entry in record.items():
        data = (out / rel).read_bytes()
        assert entry == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}, rel
    assert not set(read_back) & set(views) and "views.json" in read_back
    assert owned_files(out) == set(record) | {RECORD}


# -- the staging folder itself ------------------------------------------------------------


def test_staged_folder_failure_leaves_the_target(tmp_path):
    target = tmp_path / "t"
    with staged_folder(target) as st:
        (st / "a.txt").write_text("1")
    assert files_under(target) == {"a.txt", RECORD}
    with pytest.raises(RuntimeError), staged_folder(target) as st:
        (st / "b.txt").write_text("2")
        raise RuntimeError("boom")
    assert files_under(target) == {"a.txt", RECORD}
    _no_hidden_leftovers(tmp_path)


def test_stale_staging_of_a_dead_process_is_removed_and_old_folder_restored(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    (tmp_path / f".t.partial-{dead}").mkdir()
    (tmp_path / f".t.partial-{dead}" / "x.part.png").write_text("half")
    old = tmp_path / f".t.old-{dead}"
    old.mkdir()
    (old / "precious.txt").write_text("x")  # killed between the two renames
    with staged_folder(tmp_path / "t", overwrite=True) as st:
        (st / "new.txt").write_text("n")
    assert files_under(tmp_path / "t") == {"precious.txt", "new.txt", RECORD}
    _no_hidden_leftovers(tmp_path)


def test_a_file_as_target_is_refused(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputExistsError), staged_folder(tmp_path / "f"):
        pass
    assert (tmp_path / "f").read_text() == "x"


def test_unwritable_parent_stages_inside_the_target(tmp_path, monkeypatch):
    """A target whose parent refuses new entries (a mount point): staging goes inside
    the target, hidden, and is merged; a killed run's inner staging is removed later."""
    from pathlib import Path

    target = tmp_path / "mnt"
    target.mkdir()
    (target / "precious.txt").write_text("x")
    real_mkdir = Path.mkdir

    def refuse_beside(self, *a, **kw):
        if self.parent == tmp_path and ".partial-" in self.name:
            raise PermissionError(13, "Permission denied", str(self))
        return real_mkdir(self, *a, **kw)

    monkeypatch.setattr(Path, "mkdir", refuse_beside)
    with staged_folder(target, overwrite=True) as st:
        assert st.parent == target
        (st / "a.txt").write_text("1")
        assert files_under(target) == {"precious.txt"}  # staging is not a file of it
    assert files_under(target) == {"precious.txt", "a.txt", RECORD}
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    (target / f".hol2lfd-partial-{dead}").mkdir()
    (target / f".hol2lfd-partial-{dead}" / "half.part.png").write_text("h")
    with staged_folder(target, overwrite=True) as st:
        (st / "b.txt").write_text("2")
    assert files_under(target) == {"precious.txt", "b.txt", RECORD}  # a.txt was ours
    assert not [p for p in target.iterdir() if p.name.startswith(".hol2lfd-partial-")]


def test_atomically_written_files_get_the_mode_open_would_give(tmp_path):
    """The temporary file is private (mkstemp: 0600); the finished file has the mode a
    plain open() gives under the process's umask, as the plain write beside it shows."""
    from hol2lfd_qt.io.atomic import write_bytes

    plain = tmp_path / "plain.png"
    plain.write_bytes(b"data")
    path = write_bytes(tmp_path / "q.png", b"data")
    assert path.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777
