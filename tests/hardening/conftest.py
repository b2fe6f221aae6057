"""Fixtures of the hardening tests: a small point hologram with its config, and job files."""

from __future__ import annotations

import json

import pytest
from tests.points_preset import Z, write_point_pair


@pytest.fixture(scope="session")
def holo(tmp_path_factory):
    """A 128² RGB point hologram ``pts`` (EXR pair and NRSH config) in one folder."""
    d = tmp_path_factory.mktemp("hard-holo")
    z = Z
    write_point_pair(d, d, (0.9, 1.1))
    return {"dir": d, "z": z, "real": d / "pts_real.exr", "imag": d / "pts_imag.exr"}


def sweep_args(holo, out, *extra) -> list[str]:
    """``hol2lfd sweep`` of the fixture hologram (±10°, ψ = 4°) into ``out``; ``extra``
    adds or overrides flags (``--cols``, ``--rows``, ``--quilt``...)."""
    return [
        "sweep",
        "--real", str(holo["real"]),
        "--imag", str(holo["imag"]),
        "--config", str(holo["dir"] / "pts_000.txt"),
        "--distance", str(holo["z"]),
        "--h-range", "-10", "10",
        "--aperture", "4",
        *extra,
        "-o", str(out),
    ]  # fmt: skip


def job_entry(holo, name: str, cols: int = 2, rows: int = 1, **sweep) -> dict:
    """A job-file entry on the fixture hologram (``cols`` x ``rows`` views, ±10°)."""
    return {
        "name": name,
        "real": str(holo["real"]),
        "imag": str(holo["imag"]),
        "config": {"file": str(holo["dir"] / "pts_000.txt")},
        "sweep": {
            "distance_m": holo["z"],
            "h_range_deg": [-10.0, 10.0],
            "cols": cols,
            "rows": rows,
            "aperture_deg": 4.0,
            **sweep,
        },
        "quilt": {"width": 42 * cols, "height": 56 * rows},
    }


def write_jobs(path, entries) -> str:
    """Write a JSON job file; its path as a string."""
    path.write_text(json.dumps({"format": 1, "jobs": list(entries)}), encoding="utf-8")
    return str(path)
