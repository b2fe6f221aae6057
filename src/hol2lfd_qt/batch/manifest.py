"""The resumable-batch manifest: what each finished job was rendered from and produced.

``<out_dir>/hol2lfd-manifest.json`` records, per job name: the job's parameter key
(:meth:`Job.key`) and parameters, the SHA-256 of its two input files, and every output
file with its size and SHA-256. A job is *current* (skipped on re-run) when all of these
still match; anything else (new job, changed parameter, changed input, output missing or
modified) re-renders it, and the reason is reported.

Input checksums are cached by (absolute path, size, mtime) so a re-run of big datasets
does not re-hash unchanged files. The manifest is written atomically by the process that
drives the batch (never by workers). It carries no timestamps.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from hol2lfd_qt.app.presets import sha256_file
from hol2lfd_qt.io.atomic import write_text
from hol2lfd_qt.io.readfile import read_limited

MANIFEST_NAME = "hol2lfd-manifest.json"
MANIFEST_FORMAT = 1
#: Largest manifest read (bytes); a larger one is unreadable (everything re-renders).
MAX_MANIFEST_BYTES = 64 * 2**20


@dataclass(frozen=True)
class OutputFile:
    """One output file, relative to the batch output folder."""

    file: str
    bytes: int
    sha256: str

    def to_dict(self) -> dict:
        return {"file": self.file, "bytes": self.bytes, "sha256": self.sha256}


def describe_outputs(out_dir: Path, folder: Path, files=None) -> list[OutputFile]:
    """The files under ``folder`` (sorted), with sizes and checksums, relative to ``out_dir``.

    ``files`` (paths relative to ``folder``) limits the list to those a job made; default:
    every file.
    """
    if files is None:
        files = sorted(p for p in folder.rglob("*") if p.is_file())
    else:
        files = sorted(folder / f for f in files)
    return [
        OutputFile(p.relative_to(out_dir).as_posix(), p.stat().st_size, sha256_file(p))
        for p in files
    ]


def _flatten(d, prefix=""):
    out = {}
    if isinstance(d, dict):
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    else:
        out[prefix] = d
    return out


def changed_fields(old: dict, new: dict) -> list[str]:
    """Dotted names of the parameters that differ between two :meth:`Job.parameters`."""
    a, b = _flatten(old), _flatten(new)
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _safe_rel(f) -> bool:
    """A relative POSIX path inside the output folder (no ``..``, not absolute)."""
    if not isinstance(f, str) or not f or f.startswith("/") or "\\" in f or "\x00" in f:
        return False
    return all(part not in ("", ".", "..") for part in f.split("/"))


def _output_ok(o) -> bool:
    return (
        isinstance(o, dict)
        and set(o) == {"file", "bytes", "sha256"}
        and _safe_rel(o["file"])
        and _is_int(o["bytes"])
        and isinstance(o["sha256"], str)
    )


def _job_ok(ent) -> bool:
    return (
        isinstance(ent, dict)
        and isinstance(ent.get("key"), str)
        and isinstance(ent.get("parameters", {}), dict)
        and isinstance(ent.get("inputs"), dict)
        and isinstance(ent.get("outputs"), list)
        and all(_output_ok(o) for o in ent["outputs"])
    )


def _input_ok(ent) -> bool:
    return (
        isinstance(ent, dict)
        and _is_int(ent.get("bytes"))
        and _is_int(ent.get("mtime_ns"))
        and isinstance(ent.get("sha256"), str)
    )


def _checked(data) -> dict | None:
    """The manifest document with what is malformed left out: another format is no
    manifest, a job or input entry of the wrong shape is as if absent (that job
    re-renders, that file is hashed again); recorded outputs must lie inside the folder."""
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        return None
    jobs, inputs = data.get("jobs"), data.get("inputs")
    return {
        "jobs": {k: v for k, v in jobs.items() if _job_ok(v)} if isinstance(jobs, dict) else {},
        "inputs": (
            {k: v for k, v in inputs.items() if _input_ok(v)} if isinstance(inputs, dict) else {}
        ),
    }


class Manifest:
    """The manifest of one output folder (see the module docstring)."""

    def __init__(self, out_dir: str | Path, data: dict | None = None):
        self.out_dir = Path(out_dir)
        data = data or {}
        self.jobs: dict[str, dict] = dict(data.get("jobs", {}))
        self.input_cache: dict[str, dict] = dict(data.get("inputs", {}))

    @property
    def path(self) -> Path:
        return self.out_dir / MANIFEST_NAME

    @classmethod
    def load(cls, out_dir: str | Path) -> Manifest:
        """Read ``<out_dir>/hol2lfd-manifest.json``; a missing or unreadable one is empty
        (everything re-renders, which is always safe)."""
        out_dir = Path(out_dir)
        p = out_dir / MANIFEST_NAME
        try:
            data = _checked(json.loads(read_limited(p, limit=MAX_MANIFEST_BYTES, what="manifest")))
        except (OSError, ValueError, RecursionError):
            data = None
        return cls(out_dir, data)

    def save(self) -> Path:
        data = {
            "format": MANIFEST_FORMAT,
            "jobs": dict(sorted(self.jobs.items())),
            "inputs": dict(sorted(self.input_cache.items())),
        }
        self.out_dir.mkdir(parents=True, exist_ok=True)
        return write_text(self.path, json.dumps(data, indent=1, sort_keys=True) + "\n")

    # -- inputs ----------------------------------------------------------------------------
    def input_sha256(self, path: str | Path) -> str:
        """SHA-256 of an input file, cached by (absolute path, size, mtime_ns)."""
        p = Path(path).resolve()
        st = p.stat()
        ent = self.input_cache.get(str(p))
        if ent and ent.get("bytes") == st.st_size and ent.get("mtime_ns") == st.st_mtime_ns:
            return ent["sha256"]
        digest = sha256_file(p)
        self.input_cache[str(p)] = {
            "bytes": st.st_size,
            "mtime_ns": st.st_mtime_ns,
            "sha256": digest,
        }
        return digest

    # -- jobs ------------------------------------------------------------------------------
    def status(self, job, inputs: dict[str, str]) -> tuple[bool, str]:
        """(current, reason): whether ``job`` with these input checksums is already done."""
        ent = self.jobs.get(job.name)
        if ent is None:
            return False, "new job"
        if ent.get("key") != job.key():
            changed = changed_fields(ent.get("parameters", {}), job.parameters())
            return False, "parameters changed: " + (", ".join(changed) or "(format)")
        if ent.get("inputs") != inputs:
            return False, "input files changed"
        for o in ent.get("outputs", []):
            p = self.out_dir / o["file"]
            if not p.is_file():
                return False, f"output missing: {o['file']}"
            if p.stat().st_size != o["bytes"] or sha256_file(p) != o["sha256"]:
                return False, f"output modified: {o['file']}"
        if not ent.get("outputs"):
            return False, "no outputs recorded"
        return True, "up to date"

    def record(self, job, inputs: dict[str, str], outputs: list[OutputFile]) -> None:
        self.jobs[job.name] = {
            "key": job.key(),
            "parameters": job.parameters(),
            "inputs": dict(inputs),
            "outputs": [o.to_dict() for o in outputs],
        }

    def forget(self, name: str) -> None:
        self.jobs.pop(name, None)

    def owned(self, name: str) -> tuple[str, ...]:
        """The recorded outputs of job ``name``, relative to its folder."""
        prefix = f"{name}/"
        files = (o.get("file", "") for o in self.jobs.get(name, {}).get("outputs", []))
        return tuple(f[len(prefix) :] for f in files if isinstance(f, str) and f.startswith(prefix))
