"""CLI ``batch``: render many presets / jobs, locally or on a Dask cluster, resumably.

::

    hol2lfd batch dices4k dices8k --data-dir ~/bcom -o out
    hol2lfd batch jobs.toml --scheduler local --workers 2 --report out/report.json
    hol2lfd batch ~/frames --preset ballet8k4k -o out --scheduler tcp://head:8786

Exit status: 0 when every job rendered or was already current, 1 when any job failed
(each is listed with its reason), 2 for bad input (one-line message), 130 when SIGINT or
SIGTERM cancelled the batch: running jobs stop at their next FFT step, their folders are
left as they were, and the report says what finished. A second signal stops the workers
at once (no report). Job folders that hold files this program did not make are refused
unless ``--overwrite`` (the files are kept either way; docs/batch.md).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hol2lfd_qt.batch import dask_runner, jobs_from_args, run_batch
from hol2lfd_qt.batch.report import BatchReport
from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.progress import CancelToken, TerminalBar, drive


def dashboard_address(text: str) -> str:
    """``--dashboard`` as argparse checks it: :func:`hol2lfd_qt.batch.dask_runner.
    dashboard_address` (an empty host is loopback, never every interface)."""
    try:
        return dask_runner.dashboard_address(text)
    except ParameterError as err:
        raise argparse.ArgumentTypeError(err.reason) from None


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "batch",
        help="render many presets/jobs (local process pool or Dask), resumable, with a JSON report",
    )
    p.add_argument(
        "jobs",
        nargs="+",
        metavar="JOBS",
        help="job files (.toml with [[job]] / .json), presets (name or .toml), or "
        "folders of *_real.exr/*_imag.exr pairs (with --preset)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="local|ADDRESS",
        help="'local': a Dask LocalCluster; ADDRESS: join that Dask scheduler; "
        "default: a local process pool",
    )
    p.add_argument(
        "--dashboard",
        default=None,
        type=dashboard_address,
        metavar="HOST:PORT",
        help="with --scheduler local: serve the Dask dashboard there (default: none; the "
        "local cluster listens on loopback only; ':PORT' is 127.0.0.1:PORT)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes (default: sized to cores, jobs and memory)",
    )
    p.add_argument("-o", "--out", type=Path, default=Path("out"), help="output folder")
    p.add_argument(
        "--report",
        type=Path,
        default=None,
        help="JSON report file (default: <out>/batch-report.json); an existing file that "
        "is not a batch report is refused before the run unless --overwrite",
    )
    p.add_argument("--preset", default=None, help="preset applied to folder scans")
    p.add_argument(
        "--data-dir", type=Path, default=None, help="folder holding the presets' EXR pairs"
    )
    p.add_argument("--force", action="store_true", help="re-render jobs that are current")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="render into job folders that hold files this program did not make (those "
        "files are kept unless a new output has the same name), and replace a --report "
        "file that is not a batch report",
    )
    p.add_argument(
        "--dry-run", action="store_true", help="list the jobs and exit without rendering"
    )
    p.set_defaults(func=cmd_batch)


def _job_line(rep) -> str:
    line = f"{rep.name}: {rep.state}"
    if rep.state == "rendered":
        line += f" ({rep.views_rendered} views, {rep.timings.get('total_s', 0):.1f} s)"
    elif rep.reason:
        line += f" ({rep.reason})"
    return line


def _drive(gen, bar, cancel):
    """Run the batch generator, printing each finished job; returns the report."""
    noticed = []

    def on_event(ev) -> None:
        if cancel.cancelled and not noticed:
            noticed.append(True)
            print("batch: cancelling (a second signal stops at once)...", file=sys.stderr)
        rep = ev.payload if ev.stage == "job" else None
        if rep is not None and rep.state in ("rendered", "skipped", "failed", "cancelled"):
            if bar.enabled:
                bar.stream.write("\n")
            out = sys.stderr if rep.state == "failed" else sys.stdout
            print(_job_line(rep), file=out, flush=True)
        else:
            bar(ev)

    return drive(gen, on_event)


def cmd_batch(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"expected at least 1, got {args.workers}", field="workers")
    jobs = jobs_from_args(args.jobs, preset=args.preset, data_dir=args.data_dir)
    if args.dry_run:
        for j in jobs:
            print(
                f"{j.name}: {_inputs(j)}, {j.sweep.cols}x{j.sweep.rows} views, "
                f"z={j.sweep.distance_m:g} m, {j.sweep.engine} ({j.source})"
            )
        return 0
    report_path = BatchReport.check_target(
        args.report or Path(args.out) / "batch-report.json", overwrite=args.overwrite
    )
    signals = getattr(args, "cancel", None)  # the CLI's SIGINT/SIGTERM token
    if signals is not None:
        signals.cooperative = True
    cancel = signals.token if signals is not None else CancelToken()
    gen = run_batch(
        jobs,
        out_dir=args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        cancel=cancel,
        force=args.force,
        overwrite=args.overwrite,
        dashboard=args.dashboard,
    )
    try:
        report = _drive(gen, TerminalBar("batch"), cancel)
    finally:
        gen.close()  # after a second signal: stops the workers at once
    path = report.write(report_path)
    s = report.summary()
    rate = f", {s['views_per_s']:.2f} views/s" if s["views_per_s"] else ""
    print(
        f"batch: {s['rendered']} rendered, {s['skipped']} up to date, {s['failed']} failed, "
        f"{s['cancelled']} cancelled in {s['wall_s']:.1f} s{rate}; report {path}"
    )
    if cancel.cancelled:
        return 130
    return 0 if report.ok else 1


def _inputs(recipe) -> str:
    """The hologram a job reads, as ``--dry-run`` names it: its one file, else the pair
    (``None`` sides: the dataset's files, found in the data folder when the job runs)."""
    if recipe.hologram is not None:
        return str(recipe.hologram) + (f" ({recipe.variable})" if recipe.variable else "")
    return f"{recipe.real} + {recipe.imag}"
