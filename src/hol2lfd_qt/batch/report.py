"""The batch report: every job's state, outputs, parameters, timings and failure reason.

``BatchReport.to_dict()`` is the JSON written by ``hol2lfd batch --report FILE``::

    {"format": 1, "scheduler": "local-pool", "workers": 2, "out_dir": "...",
     "summary": {"jobs": 3, "rendered": 2, "skipped": 0, "failed": 1, "cancelled": 0,
                 "views_rendered": 8, "wall_s": 4.1, "views_per_s": 1.9,
                 "max_worker_rss_bytes": 123456789},
     "jobs": [{"name": ..., "state": "rendered" | "skipped" | "failed" | "cancelled",
               "reason": ..., "source": ..., "key": ..., "parameters": {...},
               "inputs": {"real": {"path": ..., "sha256": ...}, "imag": {...}},
               "outputs": [{"file": "<job>/<name>.png", "bytes": n, "sha256": ...}],
               "views_rendered": n, "skipped_views": [...], "clip": [lo, hi],
               "timings": {"load_s": ..., "sweep_s": ..., "write_s": ..., "total_s": ...},
               "worker": "host:pid", "peak_rss_bytes": n, "error_type": ...,
               "max_angle_deg": θ or null}, ...]}

``max_angle_deg``: for a job whose views fall outside the hologram, the largest
horizontal angle that fits (the window offers to use it).

Timings live here only, never in the rendered files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.readfile import read_limited

REPORT_FORMAT = 1
#: Largest existing report read to recognise it (bytes).
MAX_REPORT_BYTES = 64 * 2**20
STATES = ("pending", "running", "rendered", "skipped", "failed", "cancelled")


@dataclass
class JobReport:
    """The state and result of one job (also the per-job payload of progress events)."""

    name: str
    state: str = "pending"
    reason: str = ""
    source: str = ""
    key: str = ""
    parameters: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)
    outputs: list = field(default_factory=list)  # [OutputFile]
    views_done: int = 0
    views_total: int = 0
    views_rendered: int = 0
    skipped_views: list = field(default_factory=list)
    clip: tuple | None = None
    timings: dict = field(default_factory=dict)
    worker: str = ""
    peak_rss_bytes: int = 0
    error_type: str = ""
    #: views outside the hologram: the largest horizontal angle that fits
    max_angle_deg: float | None = None

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "state": self.state,
            "reason": self.reason,
            "source": self.source,
            "key": self.key,
            "parameters": self.parameters,
            "inputs": self.inputs,
            "outputs": [o.to_dict() if hasattr(o, "to_dict") else dict(o) for o in self.outputs],
            "views_rendered": self.views_rendered,
            "views_total": self.views_total,
            "skipped_views": list(self.skipped_views),
            "clip": list(self.clip) if self.clip is not None else None,
            "timings": {k: round(v, 6) for k, v in self.timings.items()},
            "worker": self.worker,
            "peak_rss_bytes": self.peak_rss_bytes,
            "error_type": self.error_type,
            "max_angle_deg": self.max_angle_deg,
        }


@dataclass
class BatchReport:
    """All jobs of one batch run, in the order they were given."""

    jobs: list[JobReport]
    out_dir: str = ""
    scheduler: str = "local-pool"
    workers: int = 0
    wall_s: float = 0.0
    render_wall_s: float = 0.0

    def by_state(self, state: str) -> list[JobReport]:
        return [j for j in self.jobs if j.state == state]

    @property
    def rendered(self) -> list[JobReport]:
        return self.by_state("rendered")

    @property
    def skipped(self) -> list[JobReport]:
        return self.by_state("skipped")

    @property
    def failed(self) -> list[JobReport]:
        return self.by_state("failed")

    @property
    def ok(self) -> bool:
        return not self.failed and not self.by_state("cancelled")

    def __getitem__(self, name: str) -> JobReport:
        for j in self.jobs:
            if j.name == name:
                return j
        raise KeyError(name)

    @property
    def views_rendered(self) -> int:
        return sum(j.views_rendered for j in self.rendered)

    def summary(self) -> dict:
        rate = self.views_rendered / self.render_wall_s if self.render_wall_s > 0 else None
        return {
            "jobs": len(self.jobs),
            **{s: len(self.by_state(s)) for s in ("rendered", "skipped", "failed", "cancelled")},
            "views_rendered": self.views_rendered,
            "wall_s": round(self.wall_s, 6),
            "render_wall_s": round(self.render_wall_s, 6),
            "views_per_s": round(rate, 6) if rate is not None else None,
            "max_worker_rss_bytes": max((j.peak_rss_bytes for j in self.jobs), default=0),
        }

    def to_dict(self) -> dict:
        return {
            "format": REPORT_FORMAT,
            "scheduler": self.scheduler,
            "workers": self.workers,
            "out_dir": self.out_dir,
            "summary": self.summary(),
            "jobs": [j.to_dict() for j in self.jobs],
        }

    @staticmethod
    def check_target(path: str | Path, *, overwrite: bool = False) -> Path:
        """Refuse, before a run, a ``--report FILE`` that would replace a user's file.

        An existing batch report (a JSON document of this format) is replaced; any other
        existing file only with ``overwrite``; a folder, a FIFO or a device never.

        Raises
        ------
        ParameterError
            Naming ``--report`` and the file.
        """
        path = Path(path)
        if not path.exists() and not path.is_symlink():
            return path
        if not path.is_file():
            raise ParameterError(f"{path}: exists and is not a regular file", field="--report")
        if overwrite or _is_report(path):
            return path
        raise ParameterError(
            f"{path}: exists and is not a batch report; give another file, or --overwrite "
            "to replace it",
            field="--report",
        )

    def write(self, path: str | Path) -> Path:
        """Write the JSON report atomically."""

        return write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")


def _is_report(path: Path) -> bool:
    """Whether ``path`` holds a batch report this program wrote (format, summary, jobs)."""
    try:
        doc = json.loads(read_limited(path, limit=MAX_REPORT_BYTES, what="report"))
    except (OSError, ValueError, RecursionError):
        return False
    return (
        isinstance(doc, dict)
        and doc.get("format") == REPORT_FORMAT
        and isinstance(doc.get("summary"), dict)
        and isinstance(doc.get("jobs"), list)
    )
